//! Rigid bodies: a shape from `dem-geometry`, a pose, a material and a motion.
//!
//! For the contact law a body has infinite mass and radius (spec, "Bodies"), so its motion is
//! either prescribed or follows a one-degree-of-freedom law ([`Motion::FreeAxle`],
//! [`Motion::ServoPlate`]) driven by the force and torque that the particles exert on it. Forces
//! and torques are accumulated each step; the torque is about the body's reference point
//! (its `position`).
use crate::error::{DemError, DemResult};
use dem_geometry::{Aabb, AnyShape, Shape};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// The shape type held by a body: any shape of `dem-geometry`, as one enum (no trait objects).
pub type BodyShape = AnyShape;

/// A spin rate about an axle [rad/s]: constant or a piecewise-linear function of time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SpinRate {
    /// Constant omega.
    Constant(f64),
    /// Points (t [s], omega [rad/s]) with increasing t; linear in between, held constant outside.
    PiecewiseLinear(Vec<(f64, f64)>),
}

impl SpinRate {
    /// omega(t).
    pub fn at(&self, t: f64) -> f64 {
        match self {
            SpinRate::Constant(w) => *w,
            SpinRate::PiecewiseLinear(pts) => {
                if pts.is_empty() {
                    return 0.0;
                }
                if t <= pts[0].0 {
                    return pts[0].1;
                }
                for w in pts.windows(2) {
                    let ((t0, w0), (t1, w1)) = (w[0], w[1]);
                    if t <= t1 {
                        return if t1 > t0 {
                            w0 + (w1 - w0) * (t - t0) / (t1 - t0)
                        } else {
                            w1
                        };
                    }
                }
                pts[pts.len() - 1].1
            }
        }
    }
    /// Check that the rate is finite and the points' times do not decrease.
    pub fn validate(&self) -> DemResult<()> {
        match self {
            SpinRate::Constant(w) if !w.is_finite() => Err(DemError::invalid("spin", w, "finite")),
            SpinRate::PiecewiseLinear(pts) => {
                if pts.iter().any(|(t, w)| !t.is_finite() || !w.is_finite()) {
                    return Err(DemError::invalid(
                        "spin points",
                        format!("{pts:?}"),
                        "finite (t, omega)",
                    ));
                }
                if pts.windows(2).any(|w| w[1].0 < w[0].0) {
                    return Err(DemError::invalid(
                        "spin points",
                        format!("{pts:?}"),
                        "non-decreasing t",
                    ));
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// How a body moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Motion {
    /// Does not move.
    Fixed,
    /// Translates at constant `velocity` [m/s, world frame] and spins at `spin` about `axle`
    /// (unit vector in the body frame, through the reference point).
    Prescribed {
        velocity: DVec3,
        axle: DVec3,
        spin: SpinRate,
    },
    /// Translates at constant `velocity` and spins freely about `axle` (body frame) with
    /// I_axle domega/dt = M_axle - M_bearing (spec, "Disc motion"). M_axle is the particles' torque
    /// about the axle; M_bearing = `bearing_torque` + `bearing_coeff` |F| opposes the spin, |F| the
    /// magnitude of the particles' force on the body (the axle load) (choice). The bearing never
    /// reverses the spin within a step: it can only bring it to zero. `spin` is the state [rad/s].
    FreeAxle {
        velocity: DVec3,
        axle: DVec3,
        inertia: f64,
        bearing_torque: f64,
        bearing_coeff: f64,
        spin: f64,
    },
    /// A compaction plate moving along `normal` (unit, world frame, pointing into the particles).
    /// The pressure is P = -F.n / `area`; the plate's speed along n is
    /// clamp(`gain` (P_target - P), -`max_speed`, `max_speed`) [gain in m/s/Pa], so it advances
    /// while the pressure is below the target and backs off above it. `speed` is the state [m/s].
    ServoPlate {
        normal: DVec3,
        target_pressure: f64,
        area: f64,
        gain: f64,
        max_speed: f64,
        speed: f64,
    },
}

impl Motion {
    /// The motion's name: "fixed", "prescribed", "free_axle" or "servo_plate".
    pub fn kind(&self) -> &'static str {
        match self {
            Motion::Fixed => "fixed",
            Motion::Prescribed { .. } => "prescribed",
            Motion::FreeAxle { .. } => "free_axle",
            Motion::ServoPlate { .. } => "servo_plate",
        }
    }

    /// Whether the body never moves.
    pub fn is_fixed(&self) -> bool {
        matches!(self, Motion::Fixed)
    }

    /// Check the parameters.
    pub fn validate(&self) -> DemResult<()> {
        let unit = |name: &str, v: DVec3| {
            if v.is_finite() && (v.length() - 1.0).abs() < 1e-9 {
                Ok(())
            } else {
                Err(DemError::invalid(name, v, "unit vector"))
            }
        };
        let fin = |name: &str, v: f64, min: f64| {
            if v.is_finite() && v >= min {
                Ok(())
            } else {
                Err(DemError::invalid(name, v, format!("finite >= {min}")))
            }
        };
        let finite_velocity = |v: &DVec3| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(DemError::invalid("motion.velocity", v, "finite"))
            }
        };
        match self {
            Motion::Fixed => Ok(()),
            Motion::Prescribed {
                velocity,
                axle,
                spin,
            } => {
                finite_velocity(velocity)?;
                unit("motion.axle", *axle)?;
                spin.validate()
            }
            Motion::FreeAxle {
                velocity,
                axle,
                inertia,
                bearing_torque,
                bearing_coeff,
                spin,
            } => {
                finite_velocity(velocity)?;
                unit("motion.axle", *axle)?;
                if !(inertia.is_finite() && *inertia > 0.0) {
                    return Err(DemError::invalid("motion.inertia", inertia, "finite > 0"));
                }
                fin("motion.bearing_torque", *bearing_torque, 0.0)?;
                fin("motion.bearing_coeff", *bearing_coeff, 0.0)?;
                fin("motion.spin", *spin, f64::MIN)
            }
            Motion::ServoPlate {
                normal,
                target_pressure,
                area,
                gain,
                max_speed,
                speed,
            } => {
                unit("motion.normal", *normal)?;
                fin("motion.target_pressure", *target_pressure, 0.0)?;
                if !(area.is_finite() && *area > 0.0) {
                    return Err(DemError::invalid("motion.area", area, "finite > 0"));
                }
                fin("motion.gain", *gain, 0.0)?;
                fin("motion.max_speed", *max_speed, 0.0)?;
                fin("motion.speed", *speed, f64::MIN)
            }
        }
    }

    /// Translational velocity [m/s, world frame].
    pub fn velocity(&self) -> DVec3 {
        match self {
            Motion::Fixed => DVec3::ZERO,
            Motion::Prescribed { velocity, .. } | Motion::FreeAxle { velocity, .. } => *velocity,
            Motion::ServoPlate { normal, speed, .. } => *speed * *normal,
        }
    }

    /// Spin about the axle [rad/s] at time `t` (0 without an axle).
    pub fn spin(&self, t: f64) -> f64 {
        match self {
            Motion::Prescribed { spin, .. } => spin.at(t),
            Motion::FreeAxle { spin, .. } => *spin,
            Motion::Fixed | Motion::ServoPlate { .. } => 0.0,
        }
    }

    /// Axle direction in the body frame, if the motion has one.
    pub fn axle(&self) -> Option<DVec3> {
        match self {
            Motion::Prescribed { axle, .. } | Motion::FreeAxle { axle, .. } => Some(*axle),
            Motion::Fixed | Motion::ServoPlate { .. } => None,
        }
    }

    /// Advance the motion's state by `dt` from time `t`, given the particles' `force` and `torque`
    /// on the body in this step and the axle in the world frame. Returns the displacement of the
    /// reference point and the rotation angle about the axle over the step (symplectic Euler: the
    /// new velocities move the pose).
    pub(crate) fn advance(
        &mut self,
        force: DVec3,
        torque: DVec3,
        axle_world: Option<DVec3>,
        t: f64,
        dt: f64,
    ) -> (DVec3, f64) {
        let omega_now = self.spin(t);
        match self {
            Motion::Fixed => (DVec3::ZERO, 0.0),
            Motion::Prescribed { velocity, .. } => (*velocity * dt, omega_now * dt),
            Motion::FreeAxle {
                velocity,
                inertia,
                bearing_torque,
                bearing_coeff,
                spin,
                ..
            } => {
                let a = axle_world.expect("free axle has an axle");
                let m_axle = torque.dot(a);
                let m_bear = *bearing_torque + *bearing_coeff * force.length();
                let w = *spin + dt * m_axle / *inertia;
                let d = dt * m_bear / *inertia;
                *spin = if w.abs() <= d {
                    0.0
                } else {
                    w - d * w.signum()
                };
                (*velocity * dt, *spin * dt)
            }
            Motion::ServoPlate {
                normal,
                target_pressure,
                area,
                gain,
                max_speed,
                speed,
            } => {
                let p = -force.dot(*normal) / *area;
                *speed = (*gain * (*target_pressure - p)).clamp(-*max_speed, *max_speed);
                (*speed * *normal * dt, 0.0)
            }
        }
    }
}

/// A rigid body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Shape in the body's own frame.
    pub shape: BodyShape,
    /// Reference point in the world [m]; torques are reported about it.
    pub position: DVec3,
    /// Orientation (body frame -> world).
    pub orientation: DQuat,
    /// Material id (index into the world's materials).
    pub material: u16,
    /// Motion law and its state.
    pub motion: Motion,
    /// Force that the particles exerted on the body in the last step [N].
    pub force: DVec3,
    /// Torque about `position` that the particles exerted in the last step [N m].
    pub torque: DVec3,
}

impl Body {
    /// A body with the given pose, material and motion.
    pub fn new(
        shape: BodyShape,
        position: DVec3,
        orientation: DQuat,
        material: u16,
        motion: Motion,
    ) -> Self {
        Body {
            shape,
            position,
            orientation,
            material,
            motion,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
        }
    }
    /// A fixed body at the world origin with the identity orientation.
    pub fn fixed(shape: BodyShape, material: u16) -> Self {
        Body::new(shape, DVec3::ZERO, DQuat::IDENTITY, material, Motion::Fixed)
    }

    /// Check the pose and the motion parameters.
    pub fn validate(&self) -> DemResult<()> {
        if !self.position.is_finite() {
            return Err(DemError::invalid("body.position", self.position, "finite"));
        }
        if !self.orientation.is_finite() || (self.orientation.length() - 1.0).abs() > 1e-9 {
            return Err(DemError::invalid(
                "body.orientation",
                self.orientation,
                "unit quaternion",
            ));
        }
        self.motion.validate()
    }

    /// Translational velocity [m/s].
    pub fn velocity(&self) -> DVec3 {
        self.motion.velocity()
    }

    /// Spin about the axle [rad/s] at time `t` (0 for bodies without an axle).
    pub fn spin(&self, t: f64) -> f64 {
        self.motion.spin(t)
    }

    /// Axle direction in the world frame, if the body has one.
    pub fn axle_world(&self) -> Option<DVec3> {
        self.motion.axle().map(|a| self.orientation * a)
    }

    /// Angular velocity [rad/s, world frame] at time `t`.
    pub fn angular_velocity(&self, t: f64) -> DVec3 {
        match self.axle_world() {
            Some(a) => self.spin(t) * a,
            None => DVec3::ZERO,
        }
    }

    /// Largest distance from the reference point to the shape's bounding box (infinite for
    /// unbounded shapes): bounds how far a surface point moves per radian of rotation.
    pub fn bounding_radius(&self) -> f64 {
        let b = self.shape.local_aabb();
        let m = b.min.abs().max(b.max.abs());
        if m.is_finite() {
            m.length()
        } else {
            f64::INFINITY
        }
    }

    /// Bounding box in the world frame (infinite when the shape is unbounded).
    pub fn world_aabb(&self) -> Aabb {
        let b = self.shape.local_aabb();
        if !(b.min.is_finite() && b.max.is_finite()) {
            return Aabb {
                min: DVec3::splat(f64::NEG_INFINITY),
                max: DVec3::splat(f64::INFINITY),
            };
        }
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { b.min.x } else { b.max.x },
                if k & 2 == 0 { b.min.y } else { b.max.y },
                if k & 4 == 0 { b.min.z } else { b.max.z },
            );
            let w = self.position + self.orientation * c;
            lo = lo.min(w);
            hi = hi.max(w);
        }
        Aabb { min: lo, max: hi }
    }

    /// Advance the motion by `dt` from time `t`, after `force` and `torque` of this step are known.
    pub(crate) fn advance(&mut self, t: f64, dt: f64) {
        let axle = self.axle_world();
        let (shift, angle) = self.motion.advance(self.force, self.torque, axle, t, dt);
        if !self.motion.is_fixed() {
            self.position += shift;
        }
        if let Some(a) = axle {
            rotate(&mut self.orientation, a, angle);
        }
    }
}

fn rotate(q: &mut DQuat, axis: DVec3, angle: f64) {
    if angle != 0.0 {
        *q = (DQuat::from_axis_angle(axis, angle) * *q).normalize();
    }
}
