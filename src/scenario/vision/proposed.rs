//! The proposed apartment of `VISION.md` as code: the world of a vision scenario
//! that describes none, and the reference the world tests measure against.

use super::world::{Apartment, Footprint, Furniture, Rect, Room, Texture};

impl Apartment {
    /// The proposed apartment of `VISION.md` in iGibson's frame (the authors' stored
    /// starts apply): hallway, alcove, passage, side room, kitchen, living room.
    pub fn proposed() -> Self {
        let room = |name: &str, area: Rect, wall_color: [f32; 3]| Room {
            name: name.to_owned(),
            area,
            wall_color,
        };
        let piece =
            |name: &str, footprint: Footprint, height: f32, color: [f32; 3], texture| Furniture {
                name: name.to_owned(),
                footprint,
                height,
                color,
                texture,
            };
        let chair = |name: &str, cx: f32, cy: f32| {
            piece(
                name,
                Footprint::Rect(Rect::new(cx - 0.225, cx + 0.225, cy - 0.225, cy + 0.225)),
                0.9,
                [0.55, 0.27, 0.12],
                Texture::Wood,
            )
        };
        Apartment {
            bounds: Rect::new(-6.0, 5.6, -4.25, 5.1),
            rooms: vec![
                room(
                    "hallway",
                    Rect::new(-0.9, 5.5, 2.55, 3.85),
                    [0.85, 0.8, 0.62],
                ),
                room("alcove", Rect::new(1.0, 2.5, 3.85, 5.0), [0.55, 0.7, 0.85]),
                room("passage", Rect::new(3.0, 4.1, 1.2, 2.55), [0.85, 0.8, 0.62]),
                room(
                    "side-room",
                    Rect::new(2.1, 5.25, -4.15, 1.2),
                    [0.6, 0.78, 0.6],
                ),
                room(
                    "kitchen",
                    Rect::new(-0.9, 2.0, -4.15, 1.55),
                    [0.92, 0.92, 0.9],
                ),
                room(
                    "living-room",
                    Rect::new(-5.9, -0.9, -4.15, 3.85),
                    [0.86, 0.62, 0.55],
                ),
            ],
            furniture: vec![
                piece(
                    "kitchen-counter",
                    Footprint::Rect(Rect::new(1.35, 2.0, -4.15, 1.55)),
                    0.9,
                    [0.3, 0.3, 0.35],
                    Texture::Panels,
                ),
                piece(
                    "dining-table",
                    Footprint::Disc {
                        center: [-3.7, 1.7],
                        radius: 0.5,
                    },
                    0.75,
                    [0.45, 0.25, 0.1],
                    Texture::Wood,
                ),
                chair("chair-1", -4.25, 1.15),
                chair("chair-2", -3.15, 1.15),
                chair("chair-3", -4.25, 2.25),
                chair("chair-4", -3.15, 2.25),
                piece(
                    "side-table",
                    Footprint::Rect(Rect::new(-3.7, -3.3, 3.25, 3.85)),
                    0.6,
                    [0.75, 0.6, 0.3],
                    Texture::Wood,
                ),
                piece(
                    "armchair",
                    Footprint::Rect(Rect::new(-2.2, -1.3, -3.75, -2.85)),
                    0.8,
                    [0.2, 0.35, 0.6],
                    Texture::Plain,
                ),
                piece(
                    "coffee-table",
                    Footprint::Rect(Rect::new(-3.9, -2.9, -2.95, -1.45)),
                    0.45,
                    [0.6, 0.45, 0.25],
                    Texture::Wood,
                ),
                piece(
                    "sofa",
                    Footprint::Rect(Rect::new(-5.75, -4.95, -3.3, -0.8)),
                    0.85,
                    [0.5, 0.15, 0.2],
                    Texture::Plain,
                ),
            ],
            height: 2.5,
            floor_color: [0.62, 0.55, 0.45],
            ceiling_color: [0.95, 0.95, 0.95],
        }
    }
}
