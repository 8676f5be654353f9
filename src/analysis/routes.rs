//! Labelling a maze path by strategy (paper section 5.2): following the left and top
//! walls, or cutting diagonally between the obstacles.
//!
//! Rule: a point runs "along the wall" when it is within `band` metres of the left
//! wall's inner face or of the top wall's inner face. A path is `wall-following`
//! when at least `fraction` of its points (up to where it stopped) run along the
//! wall; otherwise it is `diagonal` when it enters the corridor box between the
//! obstacles, and `other` when it does neither. A path that ends farther from the goal
//! than `within` (normalised distance) is `other` whatever its shape: a robot that
//! crashed on the way shows no strategy.
//!
//! The band rule reads the paper's description literally and mislabels a route that
//! keeps a metre or two off the walls. [`classify_by_side`] asks instead on which
//! side of the upper-left obstacle the path goes north: between it and the left wall
//! (the wall route) or between the two obstacles (the diagonal).

/// A path's strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PathClass {
    /// North along the left wall, then east along the top wall.
    WallFollowing,
    /// Between the obstacles.
    Diagonal,
    /// Neither.
    Other,
}

impl PathClass {
    /// Label used in tables and entity paths.
    pub fn label(self) -> &'static str {
        match self {
            PathClass::WallFollowing => "wall-following",
            PathClass::Diagonal => "diagonal",
            PathClass::Other => "other",
        }
    }
}

/// The classifier's geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathRule {
    /// x of the left wall's inner face.
    pub left_x: f64,
    /// y of the top wall's inner face.
    pub top_y: f64,
    /// Width of the band along those walls.
    pub band: f64,
    /// Fraction of points in the band that makes a path wall-following.
    pub fraction: f64,
    /// Corridor between the obstacles: `[x_lo, x_hi, y_lo, y_hi]`.
    pub corridor: [f64; 4],
    /// Only paths ending within this normalised distance of the goal get a strategy.
    pub within: f64,
}

/// Labels a path given as points `[x, y]`; repeated points at the end (the robot
/// stopped) count once.
pub fn classify(path: &[[f32; 2]], final_distance: f64, rule: &PathRule) -> PathClass {
    if final_distance > rule.within {
        return PathClass::Other;
    }
    let mut end = path.len();
    while end > 1 && path[end - 1] == path[end - 2] {
        end -= 1;
    }
    let pts = &path[..end];
    if pts.is_empty() {
        return PathClass::Other;
    }
    let along = pts
        .iter()
        .filter(|p| {
            (p[0] as f64) <= rule.left_x + rule.band || (p[1] as f64) >= rule.top_y - rule.band
        })
        .count();
    let [x0, x1, y0, y1] = rule.corridor;
    let in_corridor = pts.iter().any(|p| {
        let (x, y) = (p[0] as f64, p[1] as f64);
        (x0..=x1).contains(&x) && (y0..=y1).contains(&y)
    });
    if along as f64 >= rule.fraction * pts.len() as f64 {
        PathClass::WallFollowing
    } else if in_corridor {
        PathClass::Diagonal
    } else {
        PathClass::Other
    }
}

/// Labels a path by the side on which it passes the obstacle centred at `obstacle`:
/// where it first crosses the obstacle's centre line northwards, west of the centre
/// is [`PathClass::WallFollowing`] and east is [`PathClass::Diagonal`]. A path that
/// ends farther from the goal than `within`, or never crosses the line, is `Other`.
pub fn classify_by_side(
    path: &[[f32; 2]],
    final_distance: f64,
    obstacle: [f64; 2],
    within: f64,
) -> PathClass {
    if final_distance > within {
        return PathClass::Other;
    }
    let [cx, cy] = obstacle;
    let crossing = path.windows(2).find_map(|w| {
        let (a, b) = (w[0].map(f64::from), w[1].map(f64::from));
        (a[1] < cy && b[1] >= cy).then(|| a[0] + (b[0] - a[0]) * (cy - a[1]) / (b[1] - a[1]))
    });
    match crossing {
        Some(x) if x < cx => PathClass::WallFollowing,
        Some(_) => PathClass::Diagonal,
        None => PathClass::Other,
    }
}
