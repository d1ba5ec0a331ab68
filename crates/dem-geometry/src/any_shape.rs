//! One enum over every shape, so that bodies are stored and checkpointed without trait objects.
use serde::{Deserialize, Serialize};

use crate::{
    Aabb, BoxContainer, Cylinder, DVec3, Disc, Plane, Shape, SolidBox, SurfacePoint, TriMesh,
};

/// Any shape of this crate; implements [`Shape`] by delegating to the wrapped shape.
///
/// Serialised with serde as an externally tagged enum (`{"Disc": {...}}` in JSON). Derived data
/// (a mesh's hierarchy and adjacency, a disc's cross-section) is not written: it is rebuilt, and the
/// parameters validated, on reading.
// A mesh variant is a few hundred bytes against tens for the others; an engine holds a handful of
// bodies, so the variants are kept inline rather than boxed.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum AnyShape {
    Plane(Plane),
    SolidBox(SolidBox),
    BoxContainer(BoxContainer),
    Cylinder(Cylinder),
    Disc(Disc),
    Mesh(TriMesh),
}

impl AnyShape {
    fn inner(&self) -> &dyn Shape {
        match self {
            AnyShape::Plane(s) => s,
            AnyShape::SolidBox(s) => s,
            AnyShape::BoxContainer(s) => s,
            AnyShape::Cylinder(s) => s,
            AnyShape::Disc(s) => s,
            AnyShape::Mesh(s) => s,
        }
    }
}

impl Shape for AnyShape {
    fn query(&self, centre: DVec3, reach: f64, out: &mut Vec<SurfacePoint>) {
        self.inner().query(centre, reach, out)
    }

    fn local_aabb(&self) -> Aabb {
        self.inner().local_aabb()
    }

    #[inline]
    fn cut_area(&self, centre: DVec3, radius: f64, sp: &SurfacePoint) -> Option<f64> {
        match self {
            AnyShape::Disc(d) => d.cut_area(centre, radius, sp),
            _ => None,
        }
    }
}

macro_rules! from_shape {
    ($($variant:ident($ty:ty)),*) => {$(
        impl From<$ty> for AnyShape {
            fn from(s: $ty) -> Self {
                AnyShape::$variant(s)
            }
        }
    )*};
}
from_shape!(
    Plane(Plane),
    SolidBox(SolidBox),
    BoxContainer(BoxContainer),
    Cylinder(Cylinder),
    Disc(Disc),
    Mesh(TriMesh)
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{query, tessellated_cube};
    use crate::{CylinderKind, Sides};

    fn all_shapes() -> Vec<AnyShape> {
        vec![
            Plane::new(DVec3::new(0.0, 0.0, -0.1), DVec3::new(0.1, 0.0, 1.0))
                .unwrap()
                .into(),
            SolidBox::new(DVec3::new(0.2, 0.1, 0.05)).unwrap().into(),
            BoxContainer::new(DVec3::new(2.0, 0.75, 0.15), true)
                .unwrap()
                .into(),
            Cylinder::pipe(0.05, 0.2, 0.002).unwrap().into(),
            Cylinder::new(
                0.1,
                0.02,
                CylinderKind::Solid {
                    top: true,
                    bottom: false,
                },
            )
            .unwrap()
            .into(),
            Disc::with_edge(0.46, 0.006, 16f64.to_radians(), 0.0005)
                .unwrap()
                .into(),
            tessellated_cube(0.1, 3).with_sides(Sides::Front).into(),
        ]
    }

    #[test]
    fn serde_round_trip_keeps_shape_and_answers() {
        let shapes = all_shapes();
        let json = serde_json::to_string(&shapes).unwrap();
        let back: Vec<AnyShape> = serde_json::from_str(&json).unwrap();
        assert_eq!(back, shapes);
        let probes = [
            DVec3::new(0.01, 0.02, 0.09),
            DVec3::new(0.21, -0.05, 0.0),
            DVec3::new(0.1, 0.1, 0.1),
        ];
        for (a, b) in shapes.iter().zip(&back) {
            assert_eq!(a.local_aabb(), b.local_aabb());
            for c in probes {
                assert_eq!(query(a, c, 0.5), query(b, c, 0.5), "{a:?}");
            }
        }
    }

    #[test]
    fn reading_validates_parameters() {
        let bad = r#"{"Disc":{"diameter":0.46,"thickness":0.006,"bevel_angle":0.0,"edge_thickness":0.0}}"#;
        assert!(serde_json::from_str::<AnyShape>(bad).is_err());
        let bad_mesh = r#"{"Mesh":{"vertices":[[0,0,0],[1,0,0],[0,1,0]],"triangles":[[0,1,3]],"sides":"Both"}}"#;
        let err = serde_json::from_str::<AnyShape>(bad_mesh)
            .unwrap_err()
            .to_string();
        assert!(err.contains("names vertex 3"), "{err}");
    }

    #[test]
    fn delegates() {
        for s in all_shapes() {
            let c = DVec3::new(0.0, 0.0, 0.3);
            let direct = match &s {
                AnyShape::Plane(p) => query(p, c, 1.0),
                AnyShape::SolidBox(p) => query(p, c, 1.0),
                AnyShape::BoxContainer(p) => query(p, c, 1.0),
                AnyShape::Cylinder(p) => query(p, c, 1.0),
                AnyShape::Disc(p) => query(p, c, 1.0),
                AnyShape::Mesh(p) => query(p, c, 1.0),
            };
            assert_eq!(query(&s, c, 1.0), direct);
        }
    }
}
