//! Python bindings of the `dem` engine, exposed as `discforce._core` (private: the public names are
//! in `discforce.dem.engine`). Thin by design: convert arrays and dicts, call the engine, release
//! the GIL while stepping, map errors in `error.rs`.
use dem::dem_geometry::{self as geo, AnyShape};
use dem::{Body, DQuat, DVec3, Material, Motion, PairParams, PairTable, SpinRate};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod error;
use error::{geometry, to_py, BadCheckpointError, InvalidInputError};

fn v3(a: [f64; 3]) -> DVec3 {
    DVec3::new(a[0], a[1], a[2])
}

fn vecs(a: &PyReadonlyArray2<'_, f64>, name: &str) -> PyResult<Vec<DVec3>> {
    let a = a.as_array();
    if a.ncols() != 3 {
        return Err(InvalidInputError::new_err(format!("{name} must have shape (N, 3), got {:?}", a.shape())));
    }
    Ok(a.rows().into_iter().map(|r| DVec3::new(r[0], r[1], r[2])).collect())
}

fn array_n3<'py>(py: Python<'py>, v: &[DVec3]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 3])
}

fn get<'py, T: FromPyObject<'py>>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    d.get_item(key)?
        .ok_or_else(|| InvalidInputError::new_err(format!("missing key {key:?}")))?
        .extract()
}

fn get_or<'py, T: FromPyObject<'py>>(d: &Bound<'py, PyDict>, key: &str, default: T) -> PyResult<T> {
    match d.get_item(key)? {
        Some(v) => v.extract(),
        None => Ok(default),
    }
}

/// A rigid body's shape (a value; cloned into each body that uses it).
#[pyclass(module = "discforce._core", frozen)]
#[derive(Clone)]
struct Shape {
    inner: AnyShape,
}

#[pymethods]
impl Shape {
    /// Infinite plane through `point` with unit `normal` (the solid lies behind the normal).
    #[staticmethod]
    fn plane(point: [f64; 3], normal: [f64; 3]) -> PyResult<Self> {
        Ok(Shape { inner: AnyShape::Plane(geo::Plane::new(v3(point), v3(normal)).map_err(geometry)?) })
    }
    /// Hollow box container (walls and floor, spheres inside), centred at the origin.
    #[staticmethod]
    #[pyo3(signature = (half_extents, open_top=true))]
    fn container(half_extents: [f64; 3], open_top: bool) -> PyResult<Self> {
        Ok(Shape { inner: AnyShape::BoxContainer(geo::BoxContainer::new(v3(half_extents), open_top).map_err(geometry)?) })
    }
    /// Solid box (spheres outside), centred at the origin.
    #[staticmethod]
    fn solid_box(half_extents: [f64; 3]) -> PyResult<Self> {
        Ok(Shape { inner: AnyShape::SolidBox(geo::SolidBox::new(v3(half_extents)).map_err(geometry)?) })
    }
    /// Pipe about local z (spheres inside), inner radius, height, wall thickness (m).
    #[staticmethod]
    #[pyo3(signature = (radius, height, wall_thickness=0.0))]
    fn pipe(radius: f64, height: f64, wall_thickness: f64) -> PyResult<Self> {
        Ok(Shape { inner: AnyShape::Cylinder(geo::Cylinder::pipe(radius, height, wall_thickness).map_err(geometry)?) })
    }
    /// Solid cylinder about local z (spheres outside), with or without its caps.
    #[staticmethod]
    #[pyo3(signature = (radius, height, top=true, bottom=true))]
    fn solid_cylinder(radius: f64, height: f64, top: bool, bottom: bool) -> PyResult<Self> {
        let kind = geo::CylinderKind::Solid { top, bottom };
        Ok(Shape { inner: AnyShape::Cylinder(geo::Cylinder::new(radius, height, kind).map_err(geometry)?) })
    }
    /// The analytic bevelled flat disc: axle local z, working face z = +t/2 (see dem-geometry).
    #[staticmethod]
    #[pyo3(signature = (diameter, thickness, bevel_angle, edge_thickness=0.0))]
    fn disc(diameter: f64, thickness: f64, bevel_angle: f64, edge_thickness: f64) -> PyResult<Self> {
        let d = geo::Disc::with_edge(diameter, thickness, bevel_angle, edge_thickness).map_err(geometry)?;
        Ok(Shape { inner: AnyShape::Disc(d) })
    }
    /// A triangle mesh from vertices (M, 3) and triangles (K, 3).
    #[staticmethod]
    fn mesh(vertices: PyReadonlyArray2<'_, f64>, triangles: PyReadonlyArray2<'_, i64>) -> PyResult<Self> {
        let v = vecs(&vertices, "vertices")?;
        let t = triangles.as_array();
        if t.ncols() != 3 {
            return Err(InvalidInputError::new_err("triangles must have shape (K, 3)"));
        }
        let mut tris = Vec::with_capacity(t.nrows());
        for r in t.rows() {
            let mut tri = [0u32; 3];
            for k in 0..3 {
                tri[k] = u32::try_from(r[k]).map_err(|_| InvalidInputError::new_err(format!("triangle index {} out of range", r[k])))?;
            }
            tris.push(tri);
        }
        Ok(Shape { inner: AnyShape::Mesh(geo::TriMesh::new(v, tris).map_err(geometry)?) })
    }
    /// Surface triangles for display (vertices (M,3), triangles (K,3)) in the local frame;
    /// None for unbounded shapes.
    #[pyo3(signature = (segments=96))]
    fn surface<'py>(&self, py: Python<'py>, segments: usize) -> PyResult<Option<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>)>> {
        let mesh = match &self.inner {
            AnyShape::Disc(d) => d.tessellate(segments),
            AnyShape::Cylinder(c) => c.tessellate(segments),
            AnyShape::Mesh(m) => m.clone(),
            _ => return Ok(None),
        };
        let tris: Vec<i64> = mesh.triangles().iter().flat_map(|t| t.iter().map(|&i| i as i64)).collect();
        let nt = mesh.triangles().len();
        Ok(Some((array_n3(py, mesh.vertices())?, PyArray1::from_vec(py, tris).reshape([nt, 3])?)))
    }
    fn __repr__(&self) -> String {
        format!("Shape({:?})", std::mem::discriminant(&self.inner)).replace("Discriminant", "")
    }
}

fn motion_from(d: &Bound<'_, PyDict>) -> PyResult<Motion> {
    let kind: String = get(d, "kind")?;
    Ok(match kind.as_str() {
        "fixed" => Motion::Fixed,
        "prescribed" => {
            let spin = match d.get_item("spin")? {
                None => SpinRate::Constant(0.0),
                Some(s) => match s.extract::<f64>() {
                    Ok(w) => SpinRate::Constant(w),
                    Err(_) => SpinRate::PiecewiseLinear(s.extract::<Vec<(f64, f64)>>()?),
                },
            };
            Motion::Prescribed {
                velocity: v3(get_or(d, "velocity", [0.0; 3])?),
                axle: v3(get_or(d, "axle", [0.0, 0.0, 1.0])?),
                spin,
            }
        }
        "free_axle" => Motion::FreeAxle {
            velocity: v3(get_or(d, "velocity", [0.0; 3])?),
            axle: v3(get_or(d, "axle", [0.0, 0.0, 1.0])?),
            inertia: get(d, "inertia")?,
            bearing_torque: get_or(d, "bearing_torque", 0.0)?,
            bearing_coeff: get_or(d, "bearing_coeff", 0.0)?,
            spin: get_or(d, "spin", 0.0)?,
        },
        "servo_plate" => Motion::ServoPlate {
            normal: v3(get(d, "normal")?),
            target_pressure: get(d, "target_pressure")?,
            area: get(d, "area")?,
            gain: get(d, "gain")?,
            max_speed: get(d, "max_speed")?,
            speed: get_or(d, "speed", 0.0)?,
        },
        other => {
            return Err(InvalidInputError::new_err(format!(
                "motion kind {other:?}: allowed fixed, prescribed, free_axle, servo_plate"
            )))
        }
    })
}

fn motion_to<'py>(py: Python<'py>, m: &Motion, t: f64) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let arr = |v: DVec3| [v.x, v.y, v.z];
    d.set_item("kind", m.kind())?;
    match m {
        Motion::Fixed => {}
        Motion::Prescribed { velocity, axle, spin } => {
            d.set_item("velocity", arr(*velocity))?;
            d.set_item("axle", arr(*axle))?;
            d.set_item("spin", spin.at(t))?;
        }
        Motion::FreeAxle { velocity, axle, inertia, bearing_torque, bearing_coeff, spin } => {
            d.set_item("velocity", arr(*velocity))?;
            d.set_item("axle", arr(*axle))?;
            d.set_item("inertia", inertia)?;
            d.set_item("bearing_torque", bearing_torque)?;
            d.set_item("bearing_coeff", bearing_coeff)?;
            d.set_item("spin", spin)?;
        }
        Motion::ServoPlate { normal, target_pressure, area, gain, max_speed, speed } => {
            d.set_item("normal", arr(*normal))?;
            d.set_item("target_pressure", target_pressure)?;
            d.set_item("area", area)?;
            d.set_item("gain", gain)?;
            d.set_item("max_speed", max_speed)?;
            d.set_item("speed", speed)?;
        }
    }
    Ok(d)
}

fn quat(q: [f64; 4]) -> DQuat {
    // (w, x, y, z) at the Python edge
    DQuat::from_xyzw(q[1], q[2], q[3], q[0])
}

/// A DEM world: particles, bodies, materials and the contact law (see the `dem` crate).
#[pyclass(module = "discforce._core")]
struct World {
    inner: dem::World,
}

#[pymethods]
impl World {
    /// materials: list of dicts (density, shear_modulus, poisson, yield_strength);
    /// pairs: list of (a, b, dict(e, mu, mu_r, cohesion, n_k, n_c)); gravity (3,); domain box corners.
    #[new]
    fn new(materials: Vec<Bound<'_, PyDict>>, pairs: Vec<(u16, u16, Bound<'_, PyDict>)>, gravity: [f64; 3],
           domain_min: [f64; 3], domain_max: [f64; 3]) -> PyResult<Self> {
        let mats = materials
            .iter()
            .map(|d| {
                Ok(Material {
                    density: get(d, "density")?,
                    shear_modulus: get(d, "shear_modulus")?,
                    poisson: get(d, "poisson")?,
                    yield_strength: get(d, "yield_strength")?,
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        let mut table = PairTable::new(mats.len());
        for (a, b, d) in &pairs {
            let p = PairParams {
                e: get(d, "e")?,
                mu: get(d, "mu")?,
                mu_r: get(d, "mu_r")?,
                cohesion: get(d, "cohesion")?,
                n_k: get_or(d, "n_k", 1.0)?,
                n_c: get_or(d, "n_c", 0.0)?,
            };
            table.set(*a, *b, p).map_err(to_py)?;
        }
        let domain = dem::Domain { min: v3(domain_min), max: v3(domain_max) };
        let inner = dem::World::new(mats, table, v3(gravity), domain).map_err(to_py)?;
        Ok(World { inner })
    }

    /// A world from a checkpoint file (the file holds the bodies' shapes). `shapes`, when given,
    /// must equal the checkpoint's bodies' shapes in body order (else BadCheckpointError): a check
    /// that the file belongs to the scene the caller expects.
    #[staticmethod]
    #[pyo3(signature = (path, shapes=None))]
    fn from_checkpoint(py: Python<'_>, path: &str, shapes: Option<Vec<Shape>>) -> PyResult<Self> {
        let inner = py.allow_threads(|| dem::World::from_checkpoint(path)).map_err(to_py)?;
        if let Some(shapes) = shapes {
            let have = inner.bodies();
            if shapes.len() != have.len() {
                return Err(BadCheckpointError::new_err(format!(
                    "bad checkpoint: it has {} bodies, {} shapes given", have.len(), shapes.len()
                )));
            }
            if let Some(k) = shapes.iter().zip(have).position(|(s, b)| s.inner != b.shape) {
                return Err(BadCheckpointError::new_err(format!(
                    "bad checkpoint: body {k} has another shape than the one given"
                )));
            }
        }
        Ok(World { inner })
    }

    /// Add spheres; returns their ids (uint32, stable identities).
    #[pyo3(signature = (positions, radii, materials, velocities=None))]
    fn add_particles<'py>(&mut self, py: Python<'py>, positions: PyReadonlyArray2<'py, f64>, radii: PyReadonlyArray1<'py, f64>,
                          materials: PyReadonlyArray1<'py, u16>, velocities: Option<PyReadonlyArray2<'py, f64>>)
                          -> PyResult<Bound<'py, PyArray1<u32>>> {
        let pos = vecs(&positions, "positions")?;
        let vel = velocities.as_ref().map(|v| vecs(v, "velocities")).transpose()?;
        let ids = self
            .inner
            .add_particles(&pos, radii.as_slice()?, materials.as_slice()?, vel.as_deref())
            .map_err(to_py)?;
        Ok(PyArray1::from_vec(py, ids))
    }

    /// Add a body: shape, reference position, orientation (w, x, y, z), material id, motion dict.
    #[pyo3(signature = (shape, position, orientation, material, motion))]
    fn add_body(&mut self, shape: &Shape, position: [f64; 3], orientation: [f64; 4], material: u16,
                motion: &Bound<'_, PyDict>) -> PyResult<usize> {
        let body = Body::new(shape.inner.clone(), v3(position), quat(orientation), material, motion_from(motion)?);
        self.inner.add_body(body).map_err(to_py)
    }

    fn set_body_motion(&mut self, index: usize, motion: &Bound<'_, PyDict>) -> PyResult<()> {
        self.inner.set_body_motion(index, motion_from(motion)?).map_err(to_py)
    }
    fn set_body_pose(&mut self, index: usize, position: [f64; 3], orientation: [f64; 4]) -> PyResult<()> {
        self.inner.set_body_pose(index, v3(position), quat(orientation)).map_err(to_py)
    }
    fn body_motion<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyDict>> {
        let b = self.inner.body(index).ok_or_else(|| InvalidInputError::new_err(format!("no body {index}")))?;
        motion_to(py, &b.motion, self.inner.time())
    }
    /// (position (3,), orientation (w, x, y, z)) of a body.
    fn body_pose(&self, index: usize) -> PyResult<([f64; 3], [f64; 4])> {
        let b = self.inner.body(index).ok_or_else(|| InvalidInputError::new_err(format!("no body {index}")))?;
        let (p, q) = (b.position, b.orientation);
        Ok(([p.x, p.y, p.z], [q.w, q.x, q.y, q.z]))
    }
    /// Force of the particles on a body in the last step (N).
    fn body_force(&self, index: usize) -> PyResult<[f64; 3]> {
        let f = self.inner.body_force(index).ok_or_else(|| InvalidInputError::new_err(format!("no body {index}")))?;
        Ok([f.x, f.y, f.z])
    }
    /// Torque of the particles on a body about its reference point in the last step (N m).
    fn body_torque(&self, index: usize) -> PyResult<[f64; 3]> {
        let f = self.inner.body_torque(index).ok_or_else(|| InvalidInputError::new_err(format!("no body {index}")))?;
        Ok([f.x, f.y, f.z])
    }
    /// Spin about the body's axle (rad/s).
    fn body_spin(&self, index: usize) -> PyResult<f64> {
        self.inner.body_spin(index).ok_or_else(|| InvalidInputError::new_err(format!("no body {index}")))
    }
    fn body_shape(&self, index: usize) -> PyResult<Shape> {
        self.inner.body(index).map(|b| Shape { inner: b.shape.clone() }).ok_or_else(|| InvalidInputError::new_err(format!("no body {index}")))
    }
    #[getter]
    fn n_bodies(&self) -> usize {
        self.inner.bodies().len()
    }

    /// Periodic boundaries along x and/or y (the domain's length is the period; z never is):
    /// particles leaving a periodic face re-enter at the opposite one and interact across the
    /// seam by the minimum image; bodies are not imaged.
    fn set_periodic(&mut self, x: bool, y: bool) {
        self.inner.set_periodic(x, y)
    }
    /// Replace the world by nx x ny copies of itself side by side, every contact's history
    /// carried across the seams as inside: a periodic bed tile becomes a seam-free bed. Copy
    /// (i, j) holds particle id `id + (i ny + j) n_ids`; an axis with more than one copy must be
    /// periodic; bodies are kept as they are.
    fn tile(&mut self, nx: u32, ny: u32) -> PyResult<()> {
        self.inner.tile(nx, ny).map_err(to_py)
    }
    /// (x, y): which axes are periodic.
    #[getter]
    fn periodic(&self) -> (bool, bool) {
        self.inner.periodic()
    }
    fn set_gravity(&mut self, g: [f64; 3]) -> PyResult<()> {
        self.inner.set_gravity(v3(g)).map_err(to_py)
    }
    fn set_threads(&mut self, n: usize) -> PyResult<()> {
        self.inner.set_threads(n).map_err(to_py)
    }
    #[getter]
    fn threads(&self) -> usize {
        self.inner.threads()
    }
    fn set_time_step(&mut self, dt: f64) -> PyResult<()> {
        self.inner.set_time_step(dt).map_err(to_py)
    }
    fn set_max_speed(&mut self, v: f64) -> PyResult<()> {
        self.inner.set_max_speed(v).map_err(to_py)
    }
    #[pyo3(signature = (skin=None))]
    fn set_skin(&mut self, skin: Option<f64>) -> PyResult<()> {
        self.inner.set_skin(skin).map_err(to_py)
    }
    fn time_step(&mut self) -> PyResult<f64> {
        self.inner.time_step().map_err(to_py)
    }
    fn critical_time_step(&mut self) -> PyResult<f64> {
        self.inner.critical_time_step().map_err(to_py)
    }
    fn stability_limit(&mut self) -> PyResult<f64> {
        self.inner.stability_limit().map_err(to_py)
    }

    /// Advance n steps with the GIL released. `progress(step)` is called every `every` steps
    /// (with the GIL); returning False stops early. Ctrl-C stops at the next call and raises
    /// KeyboardInterrupt with the world in a consistent state. Returns the steps done.
    #[pyo3(signature = (n, progress=None, every=1000))]
    fn step(&mut self, py: Python<'_>, n: u64, progress: Option<PyObject>, every: u64) -> PyResult<u64> {
        let inner = &mut self.inner;
        let mut interrupted: Option<PyErr> = None;
        let every = every.max(1);
        let done = py.allow_threads(|| {
            inner.step_with_progress(n, every, |k| {
                Python::with_gil(|py| {
                    if let Err(e) = py.check_signals() {
                        interrupted = Some(e);
                        return false;
                    }
                    match &progress {
                        None => true,
                        Some(cb) => match cb.call1(py, (k,)) {
                            Ok(r) => r.extract::<Option<bool>>(py).ok().flatten().unwrap_or(true),
                            Err(e) => {
                                interrupted = Some(e);
                                false
                            }
                        },
                    }
                })
            })
        });
        if let Some(e) = interrupted {
            return Err(e);
        }
        done.map_err(to_py)
    }

    #[getter]
    fn n_particles(&self) -> usize {
        self.inner.n_particles()
    }
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }
    #[getter]
    fn step_count(&self) -> u64 {
        self.inner.step_count()
    }
    /// Particle ids in the engine's current order (it re-sorts particles in space).
    fn ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_slice(py, self.inner.ids())
    }
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.radii())
    }
    fn material_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u16>> {
        PyArray1::from_slice(py, self.inner.material_ids())
    }
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array_n3(py, self.inner.positions())
    }
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array_n3(py, self.inner.velocities())
    }
    fn omegas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array_n3(py, self.inner.omegas())
    }
    /// Sum of the contact forces on each particle in the last step (N).
    fn contact_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array_n3(py, self.inner.contact_forces())
    }
    /// Every contact of the last step as arrays: a (particle id), b (particle id or -1 for a body),
    /// body (body index or -1), point, normal, overlap, force (on a), fn_s.
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let cs = self.inner.contacts();
        let d = PyDict::new(py);
        let mut a = Vec::with_capacity(cs.len());
        let mut b = Vec::with_capacity(cs.len());
        let mut body = Vec::with_capacity(cs.len());
        let (mut point, mut normal, mut force) = (Vec::new(), Vec::new(), Vec::new());
        let (mut overlap, mut fns) = (Vec::new(), Vec::new());
        for c in &cs {
            a.push(c.a as i64);
            match c.b {
                dem::Partner::Particle(j) => {
                    b.push(j as i64);
                    body.push(-1i64);
                }
                dem::Partner::Body { index, .. } => {
                    b.push(-1);
                    body.push(index as i64);
                }
            }
            point.push(c.point);
            normal.push(c.normal);
            force.push(c.force);
            overlap.push(c.overlap);
            fns.push(c.fn_s);
        }
        d.set_item("a", PyArray1::from_vec(py, a))?;
        d.set_item("b", PyArray1::from_vec(py, b))?;
        d.set_item("body", PyArray1::from_vec(py, body))?;
        d.set_item("point", array_n3(py, &point)?)?;
        d.set_item("normal", array_n3(py, &normal)?)?;
        d.set_item("force", array_n3(py, &force)?)?;
        d.set_item("overlap", PyArray1::from_vec(py, overlap))?;
        d.set_item("fn_s", PyArray1::from_vec(py, fns))?;
        Ok(d)
    }
    /// Freeze (True) or wake (False) every particle, in the engine's current order (as
    /// positions()). A frozen particle is not integrated (freezing stops it) but still pushes on
    /// active particles and moving bodies; contacts between frozen particles, and of a frozen
    /// particle with a fixed body, sleep with their history until one side wakes. Takes effect at
    /// the next step; kept in checkpoints. Returns the number frozen.
    fn set_frozen(&mut self, mask: PyReadonlyArray1<'_, bool>) -> PyResult<usize> {
        self.inner.set_frozen(mask.as_slice()?).map_err(to_py)
    }
    /// Frozen flags (bool, current order).
    fn frozen<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, self.inner.frozen())
    }
    #[getter]
    fn n_frozen(&self) -> usize {
        self.inner.n_frozen()
    }
    /// Every particle inside the box [box_min, box_max] active; outside it, those slower than
    /// speed_below (m/s) frozen, the faster ones left as they are. Returns the number frozen.
    fn freeze_outside(&mut self, box_min: [f64; 3], box_max: [f64; 3], speed_below: f64) -> PyResult<usize> {
        self.inner.freeze_outside(v3(box_min), v3(box_max), speed_below).map_err(to_py)
    }
    fn kinetic_energy(&self) -> f64 {
        self.inner.kinetic_energy()
    }
    fn gravitational_energy(&self) -> f64 {
        self.inner.gravitational_energy()
    }
    fn elastic_energy(&self) -> f64 {
        self.inner.elastic_energy()
    }
    /// 64-bit hash of positions and velocities (bitwise state identity).
    fn state_hash(&self) -> u64 {
        self.inner.state_hash()
    }
    fn bytes_per_particle(&self) -> f64 {
        self.inner.bytes_per_particle()
    }
    fn save_checkpoint(&self, py: Python<'_>, path: &str) -> PyResult<()> {
        let inner = &self.inner;
        py.allow_threads(|| inner.save_checkpoint(path)).map_err(to_py)
    }
    /// Replace the whole state (bodies and their shapes included) by a checkpoint's; the number of
    /// threads is kept.
    fn load_checkpoint(&mut self, py: Python<'_>, path: &str) -> PyResult<()> {
        let inner = &mut self.inner;
        py.allow_threads(|| inner.load_checkpoint(path)).map_err(to_py)
    }
    fn shapes(&self) -> Vec<Shape> {
        self.inner.bodies().iter().map(|b| Shape { inner: b.shape.clone() }).collect()
    }
}

/// Version of the compiled engine.
#[pyfunction]
fn engine_version() -> &'static str {
    dem::VERSION
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(engine_version, m)?)?;
    m.add_class::<Shape>()?;
    m.add_class::<World>()?;
    error::register(m)?;
    Ok(())
}
