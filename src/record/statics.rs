//! What a recording holds for good: geometry, heat maps, bars, graphs and text logged
//! static, the same at every time.

use super::{bars, GraphNode, Recorder, Rgb};
use crate::error::{Error, Result};
use rerun::{Color, GraphEdges, GraphNodes, LineStrips2D, Points2D, Tensor, TextDocument};

impl Recorder {
    /// Logs static line strips (e.g. grid lines, walls outlines).
    pub fn static_lines(
        &self,
        entity: &str,
        strips: &[Vec<[f32; 2]>],
        color: Rgb,
        radius: f32,
    ) -> Result<()> {
        self.rec()
            .log_static(
                entity,
                &LineStrips2D::new(strips.iter().cloned())
                    .with_colors([Color::from_rgb(color[0], color[1], color[2])])
                    .with_radii([radius]),
            )
            .map_err(Error::recording)
    }
    /// Logs static labelled points (e.g. start and goal markers).
    pub fn static_points(
        &self,
        entity: &str,
        points: &[[f32; 2]],
        colors: &[Rgb],
        radius: f32,
        labels: &[&str],
    ) -> Result<()> {
        let mut p = Points2D::new(points.iter().copied())
            .with_colors(colors.iter().map(|c| Color::from_rgb(c[0], c[1], c[2])))
            .with_radii([radius]);
        if !labels.is_empty() {
            p = p.with_labels(labels.iter().copied()).with_show_labels(true);
        }
        self.rec().log_static(entity, &p).map_err(Error::recording)
    }
    /// Logs static filled boxes (walls, obstacles) with one colour and label each.
    pub fn static_boxes(
        &self,
        entity: &str,
        centers: &[[f32; 2]],
        half_sizes: &[[f32; 2]],
        colors: &[Rgb],
        labels: &[String],
    ) -> Result<()> {
        self.rec()
            .log_static(
                entity,
                &rerun::Boxes2D::from_centers_and_half_sizes(
                    centers.iter().copied(),
                    half_sizes.iter().copied(),
                )
                .with_colors(colors.iter().map(|c| Color::from_rgb(c[0], c[1], c[2])))
                .with_labels(labels.iter().cloned())
                .with_show_labels(false),
            )
            .map_err(Error::recording)
    }
    /// Logs a static heat map (`rows x cols`, row-major) as a tensor with named dimensions.
    pub fn static_heatmap(
        &self,
        entity: &str,
        rows: usize,
        cols: usize,
        data: &[f32],
        dims: [&str; 2],
        range: [f64; 2],
    ) -> Result<()> {
        let td = rerun::datatypes::TensorData::new(
            vec![rows as u64, cols as u64],
            rerun::datatypes::TensorBuffer::F32(data.to_vec().into()),
        );
        self.rec()
            .log_static(
                entity,
                &Tensor::new(td).with_dim_names(dims).with_value_range(range),
            )
            .map_err(Error::recording)
    }
    /// Logs a static bar chart.
    pub fn static_bars(&self, entity: &str, values: &[f64], color: Rgb) -> Result<()> {
        self.rec()
            .log_static(entity, &bars(values, color))
            .map_err(Error::recording)
    }
    /// Logs a static directed graph with fixed node positions.
    pub fn static_graph(
        &self,
        entity: &str,
        nodes: &[GraphNode],
        edges: &[(String, String)],
    ) -> Result<()> {
        let gn = GraphNodes::new(nodes.iter().map(|n| n.id.clone()))
            .with_labels(nodes.iter().map(|n| n.label.clone()))
            .with_positions(nodes.iter().map(|n| n.position))
            .with_colors(
                nodes
                    .iter()
                    .map(|n| Color::from_rgb(n.color[0], n.color[1], n.color[2])),
            )
            .with_radii(nodes.iter().map(|n| n.radius))
            .with_show_labels(true);
        let ge = GraphEdges::new(edges.iter().cloned()).with_directed_edges();
        self.rec()
            .log_static(entity, &[&gn as &dyn rerun::AsComponents, &ge])
            .map_err(Error::recording)
    }
    /// Logs a static markdown document.
    pub fn markdown(&self, entity: &str, text: &str) -> Result<()> {
        self.rec()
            .log_static(entity, &TextDocument::from_markdown(text))
            .map_err(Error::recording)
    }
}
