//! `illum.shade`: the lecture's equation over NumPy arrays, by the renderer's batched kernel.
//!
//! The Python layer broadcasts the arguments (as views: a constant `V` is a stride-0 array,
//! never a copy) and hands over `N`, `L`, `V` of shape S×3, each coefficient as a 0-d array
//! (one value for all) or of shape S, each colour of shape 3 or S×3. Here the points are cut
//! into chunks of [`CHUNK`], shaded in parallel: each chunk becomes a [`PointBatch`] and
//! [`shade_batch`] gives its colours.
//!
//! The kernel takes lights by position, not `L`: the point is put at `P = −d·L` with a point
//! light of intensity `I_p` at the origin, so the kernel's `L = (0 − P)/|P|` is `L` (normalised)
//! and its distance is `d`, which only the attenuation reads. Shadows are off; the material of
//! a point is the lecture's (`Material::lecture` with `O_s`).

use illum_shading::{
    shade, shade_batch, Attenuation, Light, Material, Model, PointBatch, Settings, SurfacePoint,
    Unshadowed, Vec3A,
};
use numpy::ndarray::ArrayViewD;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

/// Points per chunk: a multiple of the kernel's block, small enough that a chunk's buffers
/// stay in the cache, large enough that the set-up is nothing beside it.
const CHUNK: usize = 4096;

/// A per-point number: one for all, or an array of the points' shape.
enum Number<'a> {
    Const(f32),
    Array(ArrayViewD<'a, f32>),
}

/// A per-point colour: one for all, or an array of the points' shape × 3.
enum Color<'a> {
    Const(Vec3A),
    Array(ArrayViewD<'a, f32>),
}

/// Elements `start..start + out.len()` of `view` in C order, into `out`; a slice of the
/// array itself where it is contiguous.
fn read<'v>(view: &'v ArrayViewD<'_, f32>, start: usize, out: &'v mut [f32]) -> &'v [f32] {
    if let Some(s) = view.as_slice() {
        return &s[start..start + out.len()];
    }
    let shape = view.shape();
    let strides = view.strides();
    let nd = shape.len();
    let mut idx = vec![0usize; nd];
    let mut rem = start;
    for k in (0..nd).rev() {
        idx[k] = rem % shape[k];
        rem /= shape[k];
    }
    let mut off: isize = idx.iter().zip(strides).map(|(&i, &s)| i as isize * s).sum();
    let ptr = view.as_ptr();
    let len = out.len();
    for (j, o) in out.iter_mut().enumerate() {
        // SAFETY: `idx` is an in-bounds index of the view (it starts at the unravelled `start`
        // and advances in C order; the caller reads no further than the view's length), and
        // `off` is its offset, so this reads an element of the array.
        *o = unsafe { *ptr.offset(off) };
        if j + 1 == len {
            break;
        }
        let mut k = nd;
        while k > 0 {
            k -= 1;
            idx[k] += 1;
            off += strides[k];
            if idx[k] < shape[k] {
                break;
            }
            off -= strides[k] * shape[k] as isize;
            idx[k] = 0;
        }
    }
    out
}

impl Number<'_> {
    fn of<'a>(
        name: &str,
        a: &'a PyReadonlyArrayDyn<'_, f32>,
        shape: &[usize],
    ) -> PyResult<Number<'a>> {
        let v = a.as_array();
        if v.ndim() == 0 {
            return Ok(Number::Const(v.iter().copied().next().unwrap_or(0.0)));
        }
        if v.shape() != shape {
            return Err(PyValueError::new_err(format!(
                "{name} has shape {:?}: expected one number or the points' shape {shape:?}",
                v.shape()
            )));
        }
        Ok(Number::Array(v))
    }

    /// The values of points `start..start + len` (`buf` holds them where they must be copied).
    fn chunk<'v>(&'v self, start: usize, buf: &'v mut [f32]) -> Option<&'v [f32]> {
        match self {
            Number::Const(_) => None,
            Number::Array(v) => Some(read(v, start, buf)),
        }
    }
}

impl Color<'_> {
    fn of<'a>(
        name: &str,
        a: &'a PyReadonlyArrayDyn<'_, f32>,
        shape: &[usize],
    ) -> PyResult<Color<'a>> {
        let v = a.as_array();
        if v.shape() == [3] {
            return Ok(Color::Const(Vec3A::new(v[[0]], v[[1]], v[[2]])));
        }
        if v.ndim() != shape.len() + 1
            || v.shape()[..shape.len()] != *shape
            || v.shape()[shape.len()] != 3
        {
            return Err(PyValueError::new_err(format!(
                "{name} has shape {:?}: expected [r, g, b] or the points' shape × 3, {:?}",
                v.shape(),
                [shape, &[3]].concat()
            )));
        }
        Ok(Color::Array(v))
    }

    fn chunk<'v>(&'v self, start: usize, buf: &'v mut [f32]) -> Option<&'v [f32]> {
        match self {
            Color::Const(_) => None,
            Color::Array(v) => Some(read(v, start, buf)),
        }
    }
}

/// `s` as consecutive triples (x, y, z).
///
/// # Panics
/// If its length is not a multiple of 3.
fn triples(s: &[f32]) -> &[[f32; 3]] {
    assert_eq!(s.len() % 3, 0, "a whole number of vectors");
    // SAFETY: `[f32; 3]` has the alignment of `f32` and the size of three, so `s.len() / 3`
    // of them occupy exactly the memory of `s`, which is borrowed for the result's lifetime.
    unsafe { std::slice::from_raw_parts(s.as_ptr().cast::<[f32; 3]>(), s.len() / 3) }
}

/// The points' distances to the light: one for all, or one each.
#[derive(Clone, Copy)]
enum Dists<'a> {
    One(f32),
    Each(&'a [f32]),
}

/// Which function shades the points.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Path {
    /// [`shade_batch`], 16 points at a time.
    Batch,
    /// [`shade`], one point at a time.
    Scalar,
}

/// A value out of range, found while reading a chunk: (name, flat index, value).
type Bad = (&'static str, usize, f32);

/// The first bad value of `values` (points from `start`), if any.
fn check(
    name: &'static str,
    values: &[f32],
    start: usize,
    ok: impl Fn(f32) -> bool,
) -> Option<Bad> {
    values
        .iter()
        .position(|&x| !ok(x))
        .map(|i| (name, start + i, values[i]))
}

/// One chunk's buffers, kept per worker.
#[derive(Default)]
struct Scratch {
    n: Vec<f32>,
    l: Vec<f32>,
    v: Vec<f32>,
    k_a: Vec<f32>,
    k_d: Vec<f32>,
    k_s: Vec<f32>,
    exponent: Vec<f32>,
    d: Vec<f32>,
    o_d: Vec<f32>,
    o_s: Vec<f32>,
    batch: PointBatch,
    materials: Vec<Material>,
    colors: Vec<Vec3A>,
}

/// Shade `N`, `L`, `V` (each of shape S×3) with the lecture's equation; see the module doc.
#[pyfunction]
#[pyo3(signature = (n, l, v, k_a, k_d, k_s, exponent, o_d, o_s, i_a, i_p, d, model, attenuation, threads = None, path = "batch"))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn shade_arrays<'py>(
    py: Python<'py>,
    n: PyReadonlyArrayDyn<'py, f32>,
    l: PyReadonlyArrayDyn<'py, f32>,
    v: PyReadonlyArrayDyn<'py, f32>,
    k_a: PyReadonlyArrayDyn<'py, f32>,
    k_d: PyReadonlyArrayDyn<'py, f32>,
    k_s: PyReadonlyArrayDyn<'py, f32>,
    exponent: PyReadonlyArrayDyn<'py, f32>,
    o_d: PyReadonlyArrayDyn<'py, f32>,
    o_s: PyReadonlyArrayDyn<'py, f32>,
    i_a: [f32; 3],
    i_p: [f32; 3],
    d: PyReadonlyArrayDyn<'py, f32>,
    model: &str,
    attenuation: (String, f32, f32, f32),
    threads: Option<usize>,
    path: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
    let path = match path {
        "batch" => Path::Batch,
        "scalar" => Path::Scalar,
        other => {
            return Err(PyValueError::new_err(format!(
                "path = {other:?}: expected \"batch\" or \"scalar\""
            )))
        }
    };
    let model = Model::from_name(model).ok_or_else(|| {
        let all: Vec<&str> = Model::ALL.iter().map(|m| m.name()).collect();
        PyValueError::new_err(format!(
            "model = {model:?}: expected one of {}",
            all.join(", ")
        ))
    })?;
    let attenuation = attenuation_of(&attenuation)?;
    for (name, c) in [("I_a", i_a), ("I_p", i_p)] {
        if !c.iter().all(|x| x.is_finite() && *x >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "{name} is {c:?}: expected finite intensities ≥ 0"
            )));
        }
    }
    let full = n.shape().to_vec();
    if full.last() != Some(&3) {
        return Err(PyValueError::new_err(format!(
            "N has shape {full:?}: expected …×3 (unit vectors)"
        )));
    }
    for (name, a) in [("L", &l), ("V", &v)] {
        if a.shape() != full.as_slice() {
            return Err(PyValueError::new_err(format!(
                "{name} has shape {:?}: expected N's shape {full:?}",
                a.shape()
            )));
        }
    }
    let shape = &full[..full.len() - 1];
    let count: usize = shape.iter().product();
    let (nv, lv, vv) = (n.as_array(), l.as_array(), v.as_array());
    let k_a = Number::of("k_a", &k_a, shape)?;
    let k_d = Number::of("k_d", &k_d, shape)?;
    let k_s = Number::of("k_s", &k_s, shape)?;
    let exponent = Number::of("n", &exponent, shape)?;
    let d = Number::of("d", &d, shape)?;
    let o_d = Color::of("O_d", &o_d, shape)?;
    let o_s = Color::of("O_s", &o_s, shape)?;

    let coefficient = |x: f32| x.is_finite() && x >= 0.0;
    let mut consts: Vec<Bad> = Vec::new();
    for (name, f) in [
        ("k_a", &k_a),
        ("k_d", &k_d),
        ("k_s", &k_s),
        ("n", &exponent),
        ("d", &d),
    ] {
        if let Number::Const(x) = f {
            consts.extend(check(name, &[*x], 0, coefficient));
        }
    }
    for (name, c) in [("O_d", &o_d), ("O_s", &o_s)] {
        if let Color::Const(x) = c {
            consts.extend(check(name, &x.to_array(), 0, f32::is_finite));
        }
    }
    if let Some(&(name, _, x)) = consts.first() {
        return Err(PyValueError::new_err(format!(
            "{name} is {x}: expected a finite number{}",
            if name.starts_with('O') { "" } else { " ≥ 0" }
        )));
    }

    let settings = Settings::new(model, Vec3A::from_array(i_a));
    let lights = [Light::point(Vec3A::ZERO, Vec3A::from_array(i_p)).with_attenuation(attenuation)];
    let konst = |f: &Number| match f {
        Number::Const(x) => *x,
        Number::Array(_) => 0.0,
    };
    let kolor = |c: &Color| match c {
        Color::Const(x) => *x,
        Color::Array(_) => Vec3A::ZERO,
    };
    let uniform_material = [&k_a, &k_d, &k_s, &exponent]
        .iter()
        .all(|f| matches!(f, Number::Const(_)))
        && [&o_d, &o_s].iter().all(|c| matches!(c, Color::Const(_)));
    let lecture = |ka: f32, kd: f32, ks: f32, n: f32, od: Vec3A, os: Vec3A| Material {
        o_s: os,
        ..Material::lecture(ka, kd, ks, n, od)
    };
    let the_material = lecture(
        konst(&k_a),
        konst(&k_d),
        konst(&k_s),
        konst(&exponent),
        kolor(&o_d),
        kolor(&o_s),
    );
    let d_const = konst(&d);

    let pool = crate::pools::pool(threads)?;
    let mut out = vec![0f32; count * 3];
    let bad: Option<Bad> = py.detach(|| {
        crate::pools::install(pool.as_deref(), || {
            out.par_chunks_mut(CHUNK * 3)
                .enumerate()
                .map_init(Scratch::default, |s, (c, out)| {
                    let start = c * CHUNK;
                    let len = out.len() / 3;
                    let grow = |b: &mut Vec<f32>, k: usize| b.resize(k, 0.0);
                    for b in [&mut s.n, &mut s.l, &mut s.v, &mut s.o_d, &mut s.o_s] {
                        grow(b, 3 * len);
                    }
                    for b in [
                        &mut s.k_a,
                        &mut s.k_d,
                        &mut s.k_s,
                        &mut s.exponent,
                        &mut s.d,
                    ] {
                        grow(b, len);
                    }
                    let nn = read(&nv, 3 * start, &mut s.n);
                    let ll = read(&lv, 3 * start, &mut s.l);
                    let vv = read(&vv, 3 * start, &mut s.v);
                    let ka = k_a.chunk(start, &mut s.k_a);
                    let kd = k_d.chunk(start, &mut s.k_d);
                    let ks = k_s.chunk(start, &mut s.k_s);
                    let ex = exponent.chunk(start, &mut s.exponent);
                    let dd = d.chunk(start, &mut s.d);
                    let od = o_d.chunk(3 * start, &mut s.o_d);
                    let os = o_s.chunk(3 * start, &mut s.o_s);
                    for (name, vals) in
                        [("k_a", ka), ("k_d", kd), ("k_s", ks), ("n", ex), ("d", dd)]
                    {
                        if let Some(b) = vals.and_then(|x| check(name, x, start, coefficient)) {
                            return Some(b);
                        }
                    }
                    for (name, vals) in [("O_d", od), ("O_s", os)] {
                        if let Some(b) =
                            vals.and_then(|x| check(name, x, 3 * start, f32::is_finite))
                        {
                            return Some((b.0, b.1 / 3, b.2));
                        }
                    }
                    let at3 =
                        |a: &[f32], i: usize| Vec3A::new(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
                    let material = |i: usize| {
                        lecture(
                            ka.map_or(the_material.k_a.x, |x| x[i]),
                            kd.map_or(the_material.k_d.x, |x| x[i]),
                            ks.map_or(the_material.k_s.x, |x| x[i]),
                            ex.map_or(the_material.n, |x| x[i]),
                            od.map_or(the_material.o_d, |x| at3(x, i)),
                            os.map_or(the_material.o_s, |x| at3(x, i)),
                        )
                    };
                    // One loop over the points for every case, the distance a slice or one
                    // number, so that the compiler keeps it tight.
                    let dists = dd.map_or(Dists::One(d_const), Dists::Each);
                    let points = triples(nn)
                        .iter()
                        .zip(triples(ll))
                        .zip(triples(vv))
                        .enumerate()
                        .map(|(i, ((n, l), v))| {
                            let dist = match dists {
                                Dists::Each(x) => x[i],
                                Dists::One(x) => x,
                            };
                            SurfacePoint::new(
                                -dist * Vec3A::from_array(*l),
                                Vec3A::from_array(*n),
                                Vec3A::from_array(*v),
                            )
                        });
                    match path {
                        Path::Batch => {
                            s.batch.clear();
                            s.materials.clear();
                            if uniform_material {
                                s.materials.push(the_material);
                                for p in points {
                                    s.batch.push(&p, 0);
                                }
                            } else {
                                for (i, p) in points.enumerate() {
                                    s.materials.push(material(i));
                                    s.batch.push(&p, i as u32);
                                }
                            }
                            s.colors.resize(len, Vec3A::ZERO);
                            shade_batch(
                                &settings,
                                &s.materials,
                                &lights,
                                &s.batch,
                                Unshadowed,
                                &mut s.colors,
                            );
                            for (o, c) in out.chunks_exact_mut(3).zip(&s.colors) {
                                o[0] = c.x;
                                o[1] = c.y;
                                o[2] = c.z;
                            }
                        }
                        Path::Scalar => {
                            for ((i, p), o) in points.enumerate().zip(out.chunks_exact_mut(3)) {
                                let m = material(i);
                                let c = shade(&settings, &m, &lights, &p, |_, _| 1.0).color();
                                o.copy_from_slice(&c.to_array());
                            }
                        }
                    }
                    None
                })
                .find_first(Option::is_some)
                .flatten()
        })
    });
    if let Some((name, i, x)) = bad {
        let at = unravel(i, shape);
        return Err(PyValueError::new_err(format!(
            "{name}{at:?} is {x}: expected a finite number{}",
            if name.starts_with('O') { "" } else { " ≥ 0" }
        )));
    }
    PyArray1::from_vec(py, out).reshape(full)
}

/// The index in `shape` of flat index `i` (C order).
fn unravel(mut i: usize, shape: &[usize]) -> Vec<usize> {
    let mut idx = vec![0; shape.len()];
    for k in (0..shape.len()).rev() {
        idx[k] = i % shape[k];
        i /= shape[k];
    }
    idx
}

/// `("none", …)`, `("d0", d0, …)`, `("clamped", kc, kl, kq)` or `("opengl", kc, kl, kq)`.
fn attenuation_of(a: &(String, f32, f32, f32)) -> PyResult<Attenuation> {
    let (kind, x, y, z) = (a.0.as_str(), a.1, a.2, a.3);
    if ![x, y, z].iter().all(|v| v.is_finite() && *v >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "attenuation coefficients {:?}: expected finite numbers ≥ 0",
            [x, y, z]
        )));
    }
    match kind {
        "none" => Ok(Attenuation::None),
        "d0" => Ok(Attenuation::Elementary { d0: x }),
        "clamped" => Ok(Attenuation::Clamped {
            kc: x,
            kl: y,
            kq: z,
        }),
        "opengl" => Ok(Attenuation::OpenGl {
            kc: x,
            kl: y,
            kq: z,
        }),
        other => Err(PyValueError::new_err(format!(
            "attenuation {other:?}: expected none, d0, clamped or opengl"
        ))),
    }
}
