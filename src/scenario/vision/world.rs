//! The vision world as data: the apartment's rooms (the free space is their union, everything else inside
//! the outer bounds is wall), furniture as extruded prisms, and the checks that refuse
//! a world before any work is done.

/// An axis-aligned rectangle `[x0, x1] x [y0, y1]` in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// `[x0, x1]`, `x0 < x1`.
    pub x: [f32; 2],
    /// `[y0, y1]`, `y0 < y1`.
    pub y: [f32; 2],
}

impl Rect {
    /// The rectangle `[x0, x1] x [y0, y1]`.
    pub const fn new(x0: f32, x1: f32, y0: f32, y1: f32) -> Self {
        Rect {
            x: [x0, x1],
            y: [y0, y1],
        }
    }

    /// True if `p` lies inside or on the border.
    pub fn contains(&self, p: [f32; 2]) -> bool {
        p[0] >= self.x[0] && p[0] <= self.x[1] && p[1] >= self.y[0] && p[1] <= self.y[1]
    }

    /// True if the interiors overlap or the borders touch along a segment of positive length.
    pub fn joins(&self, other: &Rect) -> bool {
        let ox = self.x[1].min(other.x[1]) - self.x[0].max(other.x[0]);
        let oy = self.y[1].min(other.y[1]) - self.y[0].max(other.y[0]);
        (ox >= 0.0 && oy > 0.0) || (ox > 0.0 && oy >= 0.0)
    }

    /// Centre.
    pub fn center(&self) -> [f32; 2] {
        [0.5 * (self.x[0] + self.x[1]), 0.5 * (self.y[0] + self.y[1])]
    }

    /// Half extents.
    pub fn half_extents(&self) -> [f32; 2] {
        [0.5 * (self.x[1] - self.x[0]), 0.5 * (self.y[1] - self.y[0])]
    }

    /// Distance from `p` to the rectangle (0 inside).
    pub fn distance(&self, p: [f32; 2]) -> f32 {
        let dx = (self.x[0] - p[0]).max(p[0] - self.x[1]).max(0.0);
        let dy = (self.y[0] - p[1]).max(p[1] - self.y[1]).max(0.0);
        dx.hypot(dy)
    }
}

/// The ground shape of a prism.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Footprint {
    /// An axis-aligned box.
    Rect(Rect),
    /// A disc: centre and radius.
    Disc {
        /// Centre.
        center: [f32; 2],
        /// Radius.
        radius: f32,
    },
}

impl Footprint {
    /// Distance from `p` to the footprint (0 inside).
    pub fn distance(&self, p: [f32; 2]) -> f32 {
        match *self {
            Footprint::Rect(r) => r.distance(p),
            Footprint::Disc { center, radius } => {
                ((p[0] - center[0]).hypot(p[1] - center[1]) - radius).max(0.0)
            }
        }
    }

    /// The smallest rectangle holding the footprint.
    pub fn bounds(&self) -> Rect {
        match *self {
            Footprint::Rect(r) => r,
            Footprint::Disc { center, radius } => Rect::new(
                center[0] - radius,
                center[0] + radius,
                center[1] - radius,
                center[1] + radius,
            ),
        }
    }
}

/// How a surface's colour varies over it, so a camera sees its own motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Texture {
    /// One colour (with the per-face light term).
    Plain,
    /// Wood: stripes 4 cm apart along the face.
    Wood,
    /// Panels: a dark seam every 0.6 m along the face and a skirting board.
    Panels,
    /// Tiles: a 0.5 m checker with grout lines.
    Tiles,
}

impl Texture {
    /// The name a scenario file writes for it.
    pub fn name(self) -> &'static str {
        match self {
            Texture::Plain => "plain",
            Texture::Wood => "wood",
            Texture::Panels => "panels",
            Texture::Tiles => "tiles",
        }
    }

    /// Every texture's name, as a scenario file writes it.
    pub const NAMES: [&'static str; 4] = ["plain", "wood", "panels", "tiles"];

    /// The texture a scenario file names, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "plain" => Some(Texture::Plain),
            "wood" => Some(Texture::Wood),
            "panels" => Some(Texture::Panels),
            "tiles" => Some(Texture::Tiles),
            _ => None,
        }
    }

    /// Brightness factor at face coordinate `u` (metres along the face) and height `z`.
    pub fn shade(self, u: f32, z: f32) -> f32 {
        match self {
            Texture::Plain => 1.0,
            Texture::Wood => {
                if even((u / 0.04).floor()) {
                    1.0
                } else {
                    0.86
                }
            }
            Texture::Panels => {
                if z < 0.1 {
                    0.55
                } else if u.rem_euclid(0.6) < 0.03 {
                    0.7
                } else {
                    1.0
                }
            }
            Texture::Tiles => Texture::tile(u, z),
        }
    }

    /// The floor's tiles at floor point `(x, y)`: a checker of two shades, dark grout.
    pub fn tile(x: f32, y: f32) -> f32 {
        let (fx, fy) = (rem_half(x), rem_half(y));
        if fx < 0.02 || fy < 0.02 {
            0.5
        } else if even((x / 0.5).floor() + (y / 0.5).floor()) {
            1.0
        } else {
            0.8
        }
    }
}

/// `x.rem_euclid(0.5)` without `fmodf` (a software loop that took a third of the
/// renderer's time; every floor pixel calls this twice): `2x` and its distance to its
/// integer part are exact, as `fmod` is, so the value is the same (a zero may differ
/// in sign, which no comparison sees).
fn rem_half(x: f32) -> f32 {
    if x.is_nan() || x.abs() >= 1e30 {
        return x.rem_euclid(0.5);
    }
    let y = 2.0 * x;
    let r = 0.5 * (y - y.trunc());
    if r < 0.0 {
        r + 0.5
    } else {
        r
    }
}

/// Whether the integral `n` is even, as `n.rem_euclid(2.0) == 0.0` says (false for
/// infinities and NaN); every `f32` from 2^24 on is even.
fn even(n: f32) -> bool {
    n.is_finite() && (n.abs() >= 16_777_216.0 || (n as i32) % 2 == 0)
}

/// A room: part of the free space, with the colour of the walls that bound it.
#[derive(Clone, Debug, PartialEq)]
pub struct Room {
    /// Name (errors and the recording use it).
    pub name: String,
    /// The free rectangle.
    pub area: Rect,
    /// Colour of the walls seen from inside this room, RGB in [0, 1].
    pub wall_color: [f32; 3],
}

/// A static piece of furniture: a prism standing on the floor.
#[derive(Clone, Debug, PartialEq)]
pub struct Furniture {
    /// Name.
    pub name: String,
    /// Ground shape (also its collision shape).
    pub footprint: Footprint,
    /// Height in metres.
    pub height: f32,
    /// RGB in [0, 1].
    pub color: [f32; 3],
    /// Surface pattern.
    pub texture: Texture,
}

/// The apartment: outer bounds, rooms, furniture, and the surfaces around them.
#[derive(Clone, Debug, PartialEq)]
pub struct Apartment {
    /// Everything inside these bounds that is not a room is wall.
    pub bounds: Rect,
    /// The free space is the union of these.
    pub rooms: Vec<Room>,
    /// Static obstacles inside the rooms.
    pub furniture: Vec<Furniture>,
    /// Wall and ceiling height in metres.
    pub height: f32,
    /// Floor colour (tiled).
    pub floor_color: [f32; 3],
    /// Ceiling colour.
    pub ceiling_color: [f32; 3],
}

/// Why a world was refused: the object and what is wrong with it.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldError {
    /// Which object (`rooms.kitchen`, `furniture.sofa`, `start`, ...).
    pub object: String,
    /// What is wrong.
    pub problem: String,
}

impl std::fmt::Display for WorldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.object, self.problem)
    }
}

fn refuse(object: impl Into<String>, problem: impl Into<String>) -> WorldError {
    WorldError {
        object: object.into(),
        problem: problem.into(),
    }
}

impl Apartment {
    /// True if `p` lies in a room.
    pub fn in_rooms(&self, p: [f32; 2]) -> bool {
        self.rooms.iter().any(|r| r.area.contains(p))
    }

    /// The room holding `p`, if any (the first listed wins where rooms overlap).
    pub fn room_at(&self, p: [f32; 2]) -> Option<&Room> {
        self.rooms.iter().find(|r| r.area.contains(p))
    }

    /// Distance from `p` to the nearest wall or furniture (0 inside either).
    pub fn clearance(&self, p: [f32; 2]) -> f32 {
        self.clearance_among(&self.walls(), p)
    }

    /// [`Apartment::clearance`] with the walls already cut (a caller asking at many
    /// points cuts them once).
    pub fn clearance_among(&self, walls: &[Rect], p: [f32; 2]) -> f32 {
        let walls = walls
            .iter()
            .map(|w| w.distance(p))
            .fold(f32::INFINITY, f32::min);
        self.furniture
            .iter()
            .map(|f| f.footprint.distance(p))
            .fold(walls, f32::min)
    }

    /// The walls as boxes: the bounds minus the rooms, cut along every room edge and
    /// merged into runs along x.
    pub fn walls(&self) -> Vec<Rect> {
        let mut xs: Vec<f32> = vec![self.bounds.x[0], self.bounds.x[1]];
        let mut ys: Vec<f32> = vec![self.bounds.y[0], self.bounds.y[1]];
        for r in &self.rooms {
            xs.extend(r.area.x);
            ys.extend(r.area.y);
        }
        let clean = |v: &mut Vec<f32>, lim: [f32; 2]| {
            v.retain(|c| *c >= lim[0] && *c <= lim[1]);
            v.sort_by(f32::total_cmp);
            v.dedup();
        };
        clean(&mut xs, self.bounds.x);
        clean(&mut ys, self.bounds.y);
        let mut walls = Vec::new();
        for yw in ys.windows(2) {
            let mut run: Option<f32> = None;
            for (i, xw) in xs.windows(2).enumerate() {
                let c = [0.5 * (xw[0] + xw[1]), 0.5 * (yw[0] + yw[1])];
                let solid = !self.in_rooms(c);
                match (solid, run) {
                    (true, None) => run = Some(xw[0]),
                    (false, Some(x0)) => {
                        walls.push(Rect::new(x0, xw[0], yw[0], yw[1]));
                        run = None;
                    }
                    _ => {}
                }
                if i == xs.len() - 2 {
                    if let Some(x0) = run.take() {
                        walls.push(Rect::new(x0, xw[1], yw[0], yw[1]));
                    }
                }
            }
        }
        walls
    }

    /// Refuses a world that cannot be driven: rooms outside the outer wall or not
    /// joined to the others, degenerate shapes, furniture outside every room.
    pub fn check(&self) -> Result<(), WorldError> {
        let b = self.bounds;
        if !(b.x[0] < b.x[1] && b.y[0] < b.y[1]) {
            return Err(refuse("bounds", "needs x0 < x1 and y0 < y1"));
        }
        if !(self.height > 0.0 && self.height.is_finite()) {
            return Err(refuse("height", "must be a positive number of metres"));
        }
        if self.rooms.is_empty() {
            return Err(refuse("rooms", "an apartment needs at least one room"));
        }
        for r in &self.rooms {
            let name = format!("rooms.{}", r.name);
            if !(r.area.x[0] < r.area.x[1] && r.area.y[0] < r.area.y[1]) {
                return Err(refuse(name, "needs x0 < x1 and y0 < y1"));
            }
            if !(b.x[0] < r.area.x[0]
                && r.area.x[1] < b.x[1]
                && b.y[0] < r.area.y[0]
                && r.area.y[1] < b.y[1])
            {
                return Err(refuse(
                    name,
                    format!(
                        "reaches the outer wall or beyond it (bounds x {:?}, y {:?}): the apartment would be open",
                        b.x, b.y
                    ),
                ));
            }
        }
        // Rooms must form one connected free space.
        let mut joined = vec![false; self.rooms.len()];
        joined[0] = true;
        let mut grew = true;
        while grew {
            grew = false;
            for i in 0..self.rooms.len() {
                if !joined[i]
                    && (0..self.rooms.len())
                        .any(|j| joined[j] && self.rooms[i].area.joins(&self.rooms[j].area))
                {
                    joined[i] = true;
                    grew = true;
                }
            }
        }
        if let Some(i) = joined.iter().position(|j| !j) {
            return Err(refuse(
                format!("rooms.{}", self.rooms[i].name),
                format!("is walled off from room {:?}", self.rooms[0].name),
            ));
        }
        for f in &self.furniture {
            let name = format!("furniture.{}", f.name);
            let ok = match f.footprint {
                Footprint::Rect(r) => r.x[0] < r.x[1] && r.y[0] < r.y[1],
                Footprint::Disc { radius, .. } => radius > 0.0,
            };
            if !(ok && f.height > 0.0 && f.height <= self.height) {
                return Err(refuse(
                    name,
                    format!(
                        "needs a footprint of positive size and a height in (0, {}] m",
                        self.height
                    ),
                ));
            }
            if !self.in_rooms(f.footprint.bounds().center()) {
                return Err(refuse(name, "stands outside every room"));
            }
        }
        Ok(())
    }
}

/// How planar depth becomes the depth channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthEncoding {
    /// The authors' sensor: 0 outside [0.5, 5.0] m, else depth / 5.
    Authors,
    /// Depth clipped to [0, 5] m, divided by 5.
    Clipped,
}

impl DepthEncoding {
    /// The name a scenario file writes for it.
    pub fn name(self) -> &'static str {
        match self {
            DepthEncoding::Authors => "authors",
            DepthEncoding::Clipped => "clipped",
        }
    }

    /// Every encoding's name, as a scenario file writes it.
    pub const NAMES: [&'static str; 2] = ["authors", "clipped"];

    /// The encoding a scenario file names, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "authors" => Some(DepthEncoding::Authors),
            "clipped" => Some(DepthEncoding::Clipped),
            _ => None,
        }
    }

    /// The channel value of planar depth `z` metres.
    pub fn encode(self, z: f32) -> f32 {
        match self {
            DepthEncoding::Authors => {
                if (0.5..=5.0).contains(&z) {
                    z / 5.0
                } else {
                    0.0
                }
            }
            DepthEncoding::Clipped => z.clamp(0.0, 5.0) / 5.0,
        }
    }
}

/// What the two action dimensions command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionModel {
    /// Linear and angular velocity, each clipped to [-1, 1] and scaled (the paper).
    Unicycle,
    /// Left and right wheel speeds, clipped to [-1, 1] of the wheels' top speed (the
    /// authors' code).
    WheelSpeeds,
}

impl ActionModel {
    /// The name a scenario file writes for it.
    pub fn name(self) -> &'static str {
        match self {
            ActionModel::Unicycle => "unicycle",
            ActionModel::WheelSpeeds => "wheel-speeds",
        }
    }

    /// Every model's name, as a scenario file writes it.
    pub const NAMES: [&'static str; 2] = ["unicycle", "wheel-speeds"];

    /// The model a scenario file names, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "unicycle" => Some(ActionModel::Unicycle),
            "wheel-speeds" => Some(ActionModel::WheelSpeeds),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{even, rem_half};

    // The renderer's textures must keep every pixel of the shipped policies' frames.
    #[test]
    fn the_fast_remainders_equal_rem_euclid() {
        let mut xs = vec![
            0.0f32, -0.0, 0.5, -0.5, 1.0, -1.0, 0.02, -0.02, 1e-30, -1e-30,
        ];
        xs.extend([
            1e29,
            -1e29,
            1e31,
            16_777_216.0,
            16_777_217.0,
            f32::MAX,
            f32::MIN,
        ]);
        xs.extend([f32::INFINITY, f32::NEG_INFINITY, f32::NAN]);
        // Every 2^-12 step over the apartment's range, and a few off the grid.
        xs.extend((-80_000..80_000).map(|k| k as f32 / 4096.0));
        xs.extend((0..20_000).map(|k| (k as f32 * 0.7311 - 7000.0) / 1000.0));
        for x in xs {
            let (want, got) = (x.rem_euclid(0.5), rem_half(x));
            assert!(
                want == got || (want.is_nan() && got.is_nan()),
                "rem_half({x}) = {got}, rem_euclid {want}"
            );
            let n = (x / 0.5).floor();
            assert_eq!(even(n), n.rem_euclid(2.0) == 0.0, "even({n})");
        }
    }
}
