//! Shapes of rigid bodies and their contact queries against spheres.
//!
//! Every shape works in its own local frame; the engine transforms a sphere centre into that frame,
//! asks for the surface points within reach, and transforms the answers back. Lengths are in metres,
//! angles in radians.
//!
//! Shapes:
//! - [`Plane`]: an infinite plane bounding a half-space (soil bin floor, a disc-shaped floor of
//!   unbounded extent).
//! - [`SolidBox`]: a solid axis-aligned box, spheres outside (a compaction plate of finite size).
//! - [`BoxContainer`]: a hollow box, spheres inside, walls and floor and an optional lid (the soil bin).
//! - [`Cylinder`]: a pipe (spheres inside or around a thin or thick wall) or a solid cylinder with
//!   optional caps (the tray of the angle-of-repose test, a disc-shaped floor of finite radius).
//! - [`Disc`]: the analytic flat disc blade with a bevelled rim.
//! - [`TriMesh`]: a general triangle mesh, with an STL reader.
//!
//! [`AnyShape`] wraps them all in one serialisable enum, so that the engine can store bodies without
//! trait objects and write them into checkpoints.
//!
//! Conventions shared by every shape: a [`SurfacePoint`] satisfies
//! `point + normal * distance == centre` (up to rounding); the overlap of a sphere of radius `r` is
//! `r - distance`; solids and half-spaces report a negative distance when the centre lies inside them.
use glam::DQuat;
pub use glam::DVec3;
use serde::{Deserialize, Serialize};

mod any_shape;
mod boxes;
mod bvh;
mod cylinder;
mod disc;
mod error;
mod mesh;
mod plane;
mod revolve;
mod stl;
#[cfg(test)]
mod test_util;

pub use any_shape::AnyShape;
pub use boxes::{BoxContainer, ContainerFace, SolidBox};
pub use cylinder::{Cylinder, CylinderKind};
pub use disc::Disc;
pub use error::GeometryError;
pub use mesh::{MeshFeature, Sides, TriMesh};
pub use plane::Plane;

/// A point of a shape's surface near a sphere centre, in the shape's local frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfacePoint {
    /// Closest point of the surface feature to the sphere centre.
    pub point: DVec3,
    /// Unit normal pointing from the surface towards the sphere centre.
    pub normal: DVec3,
    /// Distance from the surface to the sphere centre (the overlap is radius - distance).
    pub distance: f64,
    /// Feature identifier, stable while the sphere stays on the same feature; used to key contact history.
    pub feature: u32,
}

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    /// The box containing all of space (returned by unbounded shapes such as [`Plane`]).
    pub const INFINITE: Aabb = Aabb {
        min: DVec3::NEG_INFINITY,
        max: DVec3::INFINITY,
    };

    /// The box spanned by two corners.
    pub fn new(min: DVec3, max: DVec3) -> Self {
        Aabb { min, max }
    }

    /// The smallest box holding every point (an empty iterator gives an inverted, empty box).
    pub fn from_points(points: impl IntoIterator<Item = DVec3>) -> Self {
        points.into_iter().fold(
            Aabb {
                min: DVec3::INFINITY,
                max: DVec3::NEG_INFINITY,
            },
            |b, p| Aabb {
                min: b.min.min(p),
                max: b.max.max(p),
            },
        )
    }

    /// The smallest box holding both boxes.
    pub fn union(&self, other: &Aabb) -> Self {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Whether every bound is finite.
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    /// Squared distance from `p` to the box (zero inside).
    pub fn distance_squared(&self, p: DVec3) -> f64 {
        (self.min - p)
            .max(p - self.max)
            .max(DVec3::ZERO)
            .length_squared()
    }

    /// Bounding box, in the parent frame, of this box rotated by `rotation` and then translated by
    /// `translation` (a body pose). A box with an infinite bound gives [`Aabb::INFINITE`].
    pub fn transformed(&self, rotation: DQuat, translation: DVec3) -> Aabb {
        if !self.is_finite() {
            return Aabb::INFINITE;
        }
        let centre = rotation * (0.5 * (self.min + self.max)) + translation;
        let half = 0.5 * (self.max - self.min);
        let m = glam::DMat3::from_quat(rotation);
        let extent = DVec3::new(
            m.row(0).abs().dot(half),
            m.row(1).abs().dot(half),
            m.row(2).abs().dot(half),
        );
        Aabb {
            min: centre - extent,
            max: centre + extent,
        }
    }
}

/// A rigid shape that spheres collide with.
pub trait Shape: Send + Sync + std::fmt::Debug {
    /// Append to `out` every surface point within `reach` of `centre` (local frame), at most one per
    /// feature and no duplicates where features share an edge or a vertex.
    fn query(&self, centre: DVec3, reach: f64, out: &mut Vec<SurfacePoint>);
    /// Bounding box in the local frame (infinite shapes return infinite bounds).
    fn local_aabb(&self) -> Aabb;
    /// The area of the shape's surface inside a sphere of `radius` centred at `centre` (local
    /// frame), each part projected on the plane normal to the contact's normal `sp.normal`, where it
    /// differs from the tangent plane's circle pi (radius^2 - sp.distance^2): at an edge, where the
    /// sphere cuts more than one face or a face's circle runs over the face's end. This is the
    /// wetted area whose adhesion pulls along the normal. `None` (the default) where the tangent
    /// plane's circle is exact, or where the shape does not model its edges.
    fn cut_area(&self, _centre: DVec3, _radius: f64, _sp: &SurfacePoint) -> Option<f64> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aabb_distance_and_transform() {
        let b = Aabb::new(DVec3::new(-1.0, -2.0, -3.0), DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(b.distance_squared(DVec3::ZERO), 0.0);
        assert!((b.distance_squared(DVec3::new(4.0, 0.0, 7.0)) - (9.0 + 16.0)).abs() < 1e-12);
        // A quarter turn about z swaps the x and y extents.
        let r = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let t = b.transformed(r, DVec3::new(10.0, 0.0, 0.0));
        assert!((t.min - DVec3::new(8.0, -1.0, -3.0)).length() < 1e-12);
        assert!((t.max - DVec3::new(12.0, 1.0, 3.0)).length() < 1e-12);
        assert_eq!(Aabb::INFINITE.transformed(r, DVec3::ONE), Aabb::INFINITE);
        let p = Aabb::from_points([DVec3::X, -DVec3::Y, DVec3::Z]);
        assert_eq!(
            p,
            Aabb::new(DVec3::new(0.0, -1.0, 0.0), DVec3::new(1.0, 0.0, 1.0))
        );
    }
}
