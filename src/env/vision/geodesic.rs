//! Geodesic distance to the goal over the free space eroded by the robot's radius.
//!
//! A grid Dijkstra alone measures 8-connected paths (up to 8 % long on a diagonal), so
//! the field is computed any-angle (Theta*'s rule run to every cell): a cell whose
//! neighbour's parent is in sight takes that parent, so straight stretches are
//! measured straight and a path bends only at the corners it wraps around. A query
//! point takes the best of its neighbourhood the same way.

use crate::scenario::world::Apartment;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Distances to the goal on a grid over the apartment.
#[derive(Clone, Debug)]
pub struct DistanceField {
    origin: [f64; 2],
    cell: f64,
    cols: usize,
    rows: usize,
    free: Vec<bool>,
    /// Per cell: distance from its centre to the nearest wall or furniture (0 outside the rooms).
    clearance: Vec<f32>,
    radius: f32,
    /// Per cell: distance to the goal (infinite where unreachable or blocked).
    dist: Vec<f64>,
    /// Per cell: the point its shortest path heads for first (a corner, or the goal).
    parent: Vec<[f64; 2]>,
    /// Distance from the parent to the goal.
    parent_dist: Vec<f64>,
    goal: [f64; 2],
}

#[derive(PartialEq)]
struct Open(f64, usize);

impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        // Smallest distance first; ties by index so the order is fixed.
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

impl DistanceField {
    /// The field to `goal` over cells of `cell` metres whose centres keep `radius` from
    /// every wall and piece of furniture.
    pub fn new(apartment: &Apartment, goal: [f32; 2], radius: f32, cell: f32) -> Self {
        let b = apartment.bounds;
        let cell = cell as f64;
        let cols = ((b.x[1] - b.x[0]) as f64 / cell).ceil() as usize;
        let rows = ((b.y[1] - b.y[0]) as f64 / cell).ceil() as usize;
        let origin = [b.x[0] as f64, b.y[0] as f64];
        let walls = apartment.walls();
        let clearance: Vec<f32> = (0..rows * cols)
            .map(|k| {
                let p = [
                    (origin[0] + ((k % cols) as f64 + 0.5) * cell) as f32,
                    (origin[1] + ((k / cols) as f64 + 0.5) * cell) as f32,
                ];
                if apartment.in_rooms(p) {
                    apartment.clearance_among(&walls, p)
                } else {
                    0.0
                }
            })
            .collect();
        let free = clearance.iter().map(|&c| c >= radius).collect();
        let goal = [goal[0] as f64, goal[1] as f64];
        let mut field = DistanceField {
            origin,
            cell,
            cols,
            rows,
            free,
            clearance,
            radius,
            dist: vec![f64::INFINITY; rows * cols],
            parent: vec![goal; rows * cols],
            parent_dist: vec![0.0; rows * cols],
            goal,
        };
        field.spread();
        field
    }

    fn center(&self, k: usize) -> [f64; 2] {
        [
            self.origin[0] + ((k % self.cols) as f64 + 0.5) * self.cell,
            self.origin[1] + ((k / self.cols) as f64 + 0.5) * self.cell,
        ]
    }

    fn cell_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let c = ((p[0] - self.origin[0]) / self.cell).floor();
        let r = ((p[1] - self.origin[1]) / self.cell).floor();
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.cols && (r as usize) < self.rows)
            .then_some((c as usize, r as usize))
    }

    /// The clearance at `p`, interpolated bilinearly between cell centres.
    fn clearance_at(&self, p: [f64; 2]) -> f32 {
        let fx = (p[0] - self.origin[0]) / self.cell - 0.5;
        let fy = (p[1] - self.origin[1]) / self.cell - 0.5;
        let i = (fx.floor().max(0.0) as usize).min(self.cols.saturating_sub(2));
        let j = (fy.floor().max(0.0) as usize).min(self.rows.saturating_sub(2));
        let (tx, ty) = (
            (fx - i as f64).clamp(0.0, 1.0) as f32,
            (fy - j as f64).clamp(0.0, 1.0) as f32,
        );
        let at = |c: usize, r: usize| self.clearance[r * self.cols + c];
        let (i1, j1) = ((i + 1).min(self.cols - 1), (j + 1).min(self.rows - 1));
        let low = at(i, j) * (1.0 - tx) + at(i1, j) * tx;
        let high = at(i, j1) * (1.0 - tx) + at(i1, j1) * tx;
        low * (1.0 - ty) + high * ty
    }

    /// True if a disc of the robot's radius can slide along `a -> b`: the clearance,
    /// sampled every 3/4 cell, never falls below the radius (1 mm of slack for the
    /// interpolation). Checking the clearance rather than whole blocked cells keeps
    /// paths from being pushed half a cell away from every corner.
    fn sight(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let steps = (dist(a, b) / (0.75 * self.cell)).ceil().max(1.0) as usize;
        (0..=steps).all(|k| {
            let t = k as f64 / steps as f64;
            let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            self.clearance_at(q) >= self.radius - 1e-3
        })
    }

    fn spread(&mut self) {
        let mut open = BinaryHeap::new();
        let goal = self.goal;
        let Some((gc, gr)) = self.cell_of(goal) else {
            return;
        };
        // Seed the goal's neighbourhood with straight distances to the goal itself.
        for dr in -1..=1isize {
            for dc in -1..=1isize {
                let (c, r) = (gc as isize + dc, gr as isize + dr);
                if c < 0 || r < 0 || c as usize >= self.cols || r as usize >= self.rows {
                    continue;
                }
                let k = r as usize * self.cols + c as usize;
                if self.free[k] && self.sight(self.center(k), goal) {
                    self.dist[k] = dist(self.center(k), goal);
                    open.push(Open(self.dist[k], k));
                }
            }
        }
        let mut done = vec![false; self.free.len()];
        while let Some(Open(g, k)) = open.pop() {
            if done[k] || g > self.dist[k] {
                continue;
            }
            done[k] = true;
            let (c, r) = ((k % self.cols) as isize, (k / self.cols) as isize);
            for dr in -1..=1isize {
                for dc in -1..=1isize {
                    let (nc, nr) = (c + dc, r + dr);
                    if (dc, dr) == (0, 0)
                        || nc < 0
                        || nr < 0
                        || nc as usize >= self.cols
                        || nr as usize >= self.rows
                    {
                        continue;
                    }
                    let n = nr as usize * self.cols + nc as usize;
                    if !self.free[n] || done[n] {
                        continue;
                    }
                    let pn = self.center(n);
                    let (p, pd) = (self.parent[k], self.parent_dist[k]);
                    let (cand, par, par_d) = if self.sight(pn, p) {
                        (pd + dist(pn, p), p, pd)
                    } else {
                        let pk = self.center(k);
                        (g + dist(pn, pk), pk, g)
                    };
                    if cand < self.dist[n] {
                        self.dist[n] = cand;
                        self.parent[n] = par;
                        self.parent_dist[n] = par_d;
                        open.push(Open(cand, n));
                    }
                }
            }
        }
    }

    /// Geodesic distance from `p` to the goal (infinite if no free cell near `p` reaches it).
    pub fn distance(&self, p: [f32; 2]) -> f64 {
        let p = [p[0] as f64, p[1] as f64];
        let Some((c, r)) = self.cell_of(p) else {
            return f64::INFINITY;
        };
        // Widen the neighbourhood until it holds a reachable cell.
        for reach in 1..=4isize {
            let mut best = f64::INFINITY;
            for dr in -reach..=reach {
                for dc in -reach..=reach {
                    let (nc, nr) = (c as isize + dc, r as isize + dr);
                    if nc < 0 || nr < 0 || nc as usize >= self.cols || nr as usize >= self.rows {
                        continue;
                    }
                    let k = nr as usize * self.cols + nc as usize;
                    if !self.dist[k].is_finite() {
                        continue;
                    }
                    let via = if self.sight(p, self.parent[k]) {
                        self.parent_dist[k] + dist(p, self.parent[k])
                    } else {
                        self.dist[k] + dist(p, self.center(k))
                    };
                    best = best.min(via);
                }
            }
            if best.is_finite() {
                return best;
            }
        }
        f64::INFINITY
    }

    /// True if `p`'s own cell is free and reaches the goal.
    pub fn reachable(&self, p: [f32; 2]) -> bool {
        self.cell_of([p[0] as f64, p[1] as f64])
            .is_some_and(|(c, r)| self.dist[r * self.cols + c].is_finite())
    }
}
