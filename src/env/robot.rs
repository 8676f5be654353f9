//! Differential-drive kinematics (heading measured from +y, anticlockwise positive).

/// Position in metres and heading in radians.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// x in metres.
    pub x: f32,
    /// y in metres.
    pub y: f32,
    /// Heading from +y, anticlockwise, in radians.
    pub theta: f32,
}

impl Pose {
    /// The unit vector the robot faces: `(-sin theta, cos theta)`.
    pub fn facing(&self, offset: f32) -> [f32; 2] {
        let a = self.theta + offset;
        [-a.sin(), a.cos()]
    }

    /// Position as an array.
    pub fn xy(&self) -> [f32; 2] {
        [self.x, self.y]
    }
}

/// The robot's motion model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffDrive {
    /// Forward speed in m/s.
    pub speed: f32,
    /// Time step in seconds.
    pub dt: f32,
    /// Heading rate per unit of turn command, rad/s.
    pub turn_gain: f32,
    /// The fed-back previous command is divided by this.
    pub command_limit: f32,
    /// Commands are clipped to `[lo, hi]` (either may be infinite).
    pub limits: [f32; 2],
}

impl DiffDrive {
    /// Clips a turn command to the allowed range.
    pub fn clip(&self, u: f64) -> f32 {
        (u as f32).clamp(self.limits[0], self.limits[1])
    }

    /// One Euler step: `x += -v sin(theta) dt, y += v cos(theta) dt, theta += gain u dt`,
    /// with the heading of the start of the step (the authors' update).
    pub fn step(&self, p: Pose, u: f32) -> Pose {
        Pose {
            x: p.x - self.speed * p.theta.sin() * self.dt,
            y: p.y + self.speed * p.theta.cos() * self.dt,
            theta: p.theta + self.turn_gain * u * self.dt,
        }
    }
}
