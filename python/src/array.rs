//! numpy arrays to images and back: (H, W), (H, W, C) with C from 1 to 4,
//! or (N, H, W, C), of uint8, uint16 or float32, copied (so that strided
//! arrays work) into the layouts the Rust decoders produce.

use image::{DynamicImage, ImageBuffer};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use nyquist::image_io::{Channels, Depth, Layout};
use nyquist::{ResizeOptions, Resizer};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Samples of one dtype.
#[derive(Debug)]
enum Data {
    U8(Vec<u8>),
    U16(Vec<u16>),
    F32(Vec<f32>),
}

/// One image, in the layout the decoders give its dtype and channel count,
/// with the channel count it came in (float grey is held as colour, as a
/// float TIFF's is, and given back as grey).
#[derive(Debug)]
struct Item {
    img: DynamicImage,
    c: usize,
}

/// The array's shape, to give back the same one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shape {
    /// (H, W): grey without a channel axis.
    Plane,
    /// (H, W, C).
    Image,
    /// (N, H, W, C).
    Batch,
}

/// The images of one array (or of several, for `resize_many`).
#[derive(Debug)]
pub struct Images {
    items: Vec<Item>,
    shape: Shape,
}

/// How many images each array of a concatenation held, and its shape.
pub struct Parts(Vec<(usize, Shape)>);

fn dtype_of(obj: &Bound<'_, PyAny>) -> String {
    match obj.getattr("dtype") {
        Ok(d) => d.str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into()),
        Err(_) => format!("a {} (not an array)", obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()),
    }
}

fn shape_error(shape: &[usize]) -> PyErr {
    PyValueError::new_err(format!(
        "img must have shape (H, W), (H, W, C) with C from 1 to 4, or (N, H, W, C), with H, W and N at least 1; got {shape:?}"
    ))
}

/// The samples of an array, in C order: one copy (a memcpy where the array
/// is contiguous already).
fn samples<T: numpy::Element + Copy>(a: &PyReadonlyArrayDyn<'_, T>) -> (Vec<usize>, Vec<T>) {
    let v = a.as_array();
    let shape = v.shape().to_vec();
    let data = match v.as_slice() {
        Some(s) => s.to_vec(),
        None => v.iter().copied().collect(),
    };
    (shape, data)
}

/// Splits the samples of an array of `shape` into images.
fn items(shape: &[usize], mut data: Data) -> PyResult<(Vec<Item>, Shape)> {
    let (n, h, w, c, kind) = match *shape {
        [h, w] => (1, h, w, 1, Shape::Plane),
        [h, w, c] => (1, h, w, c, Shape::Image),
        [n, h, w, c] => (n, h, w, c, Shape::Batch),
        _ => return Err(shape_error(shape)),
    };
    if n == 0 || h == 0 || w == 0 || !(1..=4).contains(&c) {
        return Err(shape_error(shape));
    }
    let (Ok(w32), Ok(h32)) = (u32::try_from(w), u32::try_from(h)) else {
        return Err(PyValueError::new_err(format!("img is {w}x{h}: each side must be below 2^32")));
    };
    let per = h * w * c;
    let mut out = Vec::with_capacity(n);
    for i in (0..n).rev() {
        // From the back, so that the last image takes the buffer itself.
        let part = match &mut data {
            Data::U8(v) => Data::U8(if i == 0 { std::mem::take(v) } else { v.split_off(i * per) }),
            Data::U16(v) => Data::U16(if i == 0 { std::mem::take(v) } else { v.split_off(i * per) }),
            Data::F32(v) => Data::F32(if i == 0 { std::mem::take(v) } else { v.split_off(i * per) }),
        };
        out.push(Item { img: to_image(w32, h32, c, part), c });
    }
    out.reverse();
    Ok((out, kind))
}

/// `obj` as a numpy array: an array as it is, and anything numpy can view
/// (a PIL image, an object with `__array__` or `__array_interface__`, a
/// buffer) through `numpy.asarray`, which copies only where it must.
pub fn viewed<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if obj.cast::<numpy::PyUntypedArray>().is_ok() {
        return Ok(obj.clone());
    }
    let refused = || {
        let kind = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        pyo3::exceptions::PyTypeError::new_err(format!(
            "img must be a numpy array or something numpy can view (a PIL image, __array__, a buffer), got {kind}"
        ))
    };
    let np = obj.py().import("numpy")?;
    let a = np.getattr("asarray")?.call1((obj,)).map_err(|_| refused())?;
    // numpy wraps any other object in an array of objects: not a view.
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind == "O" {
        return Err(refused());
    }
    Ok(a)
}

impl Images {
    /// The images of a numpy array, or of anything [`viewed`] takes.
    pub fn from_array(obj: &Bound<'_, PyAny>) -> PyResult<Images> {
        let obj = &viewed(obj)?;
        let (shape, data) = if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, u8>>() {
            let (s, v) = samples(&a);
            (s, Data::U8(v))
        } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, u16>>() {
            let (s, v) = samples(&a);
            (s, Data::U16(v))
        } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f32>>() {
            let (s, v) = samples(&a);
            (s, Data::F32(v))
        } else {
            return Err(PyValueError::new_err(format!(
                "img must be a numpy array of uint8, uint16 or float32, got {}",
                dtype_of(obj)
            )));
        };
        let (items, shape) = items(&shape, data)?;
        Ok(Images { items, shape })
    }

    /// A decoded image, in its own channels.
    pub fn single(img: DynamicImage) -> Images {
        let c = usize::from(img.color().channel_count());
        Images { items: vec![Item { img, c }], shape: if c == 1 { Shape::Plane } else { Shape::Image } }
    }

    /// How many images.
    pub fn count(&self) -> usize {
        self.items.len()
    }

    /// Image `i`.
    pub fn image(&self, i: usize) -> &DynamicImage {
        &self.items[i].img
    }

    /// The same arrays with `results` (one per image, in order) in place of
    /// the images.
    pub fn with_results(&self, results: Vec<DynamicImage>) -> Images {
        let items = self.items.iter().zip(results).map(|(item, img)| Item { img, c: item.c }).collect();
        Images { items, shape: self.shape }
    }

    /// Every image of `arrays`, one after another, and what each array held.
    pub fn concat(arrays: Vec<Images>) -> (Images, Parts) {
        let parts = Parts(arrays.iter().map(|a| (a.items.len(), a.shape)).collect());
        let items = arrays.into_iter().flat_map(|a| a.items).collect();
        (Images { items, shape: Shape::Batch }, parts)
    }

    /// Splits a [`Self::concat`] back into its arrays.
    pub fn split(self, parts: &Parts) -> Vec<Images> {
        let mut items = self.items.into_iter();
        parts.0.iter().map(|&(n, shape)| Images { items: items.by_ref().take(n).collect(), shape }).collect()
    }

    /// One numpy array: a batch stacks its images (all the same size).
    pub fn into_array(self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let first = &self.items[0];
        let (w, h, c) = (first.img.width() as usize, first.img.height() as usize, first.c);
        let dims: Vec<usize> = match self.shape {
            Shape::Plane => vec![h, w],
            Shape::Image => vec![h, w, c],
            Shape::Batch => vec![self.items.len(), h, w, c],
        };
        let mut parts = self.items.into_iter().map(|i| from_image(i.img, i.c));
        let first = parts.next().expect("an array holds at least one image");
        macro_rules! stack {
            ($variant:ident, $v:expr) => {{
                let mut all = $v;
                for part in parts {
                    match part {
                        Data::$variant(v) => all.extend(v),
                        _ => unreachable!("one dtype per array"),
                    }
                }
                to_numpy(py, all, &dims)
            }};
        }
        match first {
            Data::U8(v) => stack!(U8, v),
            Data::U16(v) => stack!(U16, v),
            Data::F32(v) => stack!(F32, v),
        }
    }
}

/// `data` (`w × h × c` samples) as the decoders' layout for it.
fn to_image(w: u32, h: u32, c: usize, data: Data) -> DynamicImage {
    let fits = "the sample count matches the shape";
    // Float grey (and grey + alpha) spread to colour.
    let spread = |v: Vec<f32>, alpha: bool| -> Vec<f32> {
        let step = if alpha { 2 } else { 1 };
        v.chunks_exact(step).flat_map(|p| if alpha { vec![p[0], p[0], p[0], p[1]] } else { vec![p[0]; 3] }).collect()
    };
    match (data, c) {
        (Data::U8(v), 1) => DynamicImage::ImageLuma8(ImageBuffer::from_raw(w, h, v).expect(fits)),
        (Data::U8(v), 2) => DynamicImage::ImageLumaA8(ImageBuffer::from_raw(w, h, v).expect(fits)),
        (Data::U8(v), 3) => DynamicImage::ImageRgb8(ImageBuffer::from_raw(w, h, v).expect(fits)),
        (Data::U8(v), _) => DynamicImage::ImageRgba8(ImageBuffer::from_raw(w, h, v).expect(fits)),
        (Data::U16(v), 1) => DynamicImage::ImageLuma16(ImageBuffer::from_raw(w, h, v).expect(fits)),
        (Data::U16(v), 2) => DynamicImage::ImageLumaA16(ImageBuffer::from_raw(w, h, v).expect(fits)),
        (Data::U16(v), 3) => DynamicImage::ImageRgb16(ImageBuffer::from_raw(w, h, v).expect(fits)),
        (Data::U16(v), _) => DynamicImage::ImageRgba16(ImageBuffer::from_raw(w, h, v).expect(fits)),
        (Data::F32(v), 1) => DynamicImage::ImageRgb32F(ImageBuffer::from_raw(w, h, spread(v, false)).expect(fits)),
        (Data::F32(v), 2) => DynamicImage::ImageRgba32F(ImageBuffer::from_raw(w, h, spread(v, true)).expect(fits)),
        (Data::F32(v), 3) => DynamicImage::ImageRgb32F(ImageBuffer::from_raw(w, h, v).expect(fits)),
        (Data::F32(v), _) => DynamicImage::ImageRgba32F(ImageBuffer::from_raw(w, h, v).expect(fits)),
    }
}

/// `img`'s samples with `channels` per pixel (float colour back to the
/// grey it was spread from).
fn from_image(img: DynamicImage, channels: usize) -> Data {
    match img {
        DynamicImage::ImageLuma8(b) => Data::U8(b.into_raw()),
        DynamicImage::ImageLumaA8(b) => Data::U8(b.into_raw()),
        DynamicImage::ImageRgb8(b) => Data::U8(b.into_raw()),
        DynamicImage::ImageRgba8(b) => Data::U8(b.into_raw()),
        DynamicImage::ImageLuma16(b) => Data::U16(b.into_raw()),
        DynamicImage::ImageLumaA16(b) => Data::U16(b.into_raw()),
        DynamicImage::ImageRgb16(b) => Data::U16(b.into_raw()),
        DynamicImage::ImageRgba16(b) => Data::U16(b.into_raw()),
        DynamicImage::ImageRgb32F(b) if channels == 1 => {
            Data::F32(b.into_raw().chunks_exact(3).map(|p| p[0]).collect())
        }
        DynamicImage::ImageRgb32F(b) => Data::F32(b.into_raw()),
        other => {
            let v = other.into_rgba32f().into_raw();
            if channels == 2 {
                Data::F32(v.chunks_exact(4).flat_map(|p| [p[0], p[3]]).collect())
            } else {
                Data::F32(v)
            }
        }
    }
}

/// The (width, height) of each image of an array of shape (H, W),
/// (H, W, C) or (N, H, W, C) that the resize accepted.
pub fn sizes(obj: &Bound<'_, PyAny>) -> PyResult<Vec<(usize, usize)>> {
    let shape: Vec<usize> = obj.getattr("shape")?.extract()?;
    Ok(match shape[..] {
        [h, w] | [h, w, _] => vec![(w, h)],
        [n, h, w, _] => vec![(w, h); n.min(1)],
        _ => Vec::new(),
    })
}

/// Resizes a C-contiguous (H, W) or (H, W, C) array read in place (no
/// copy of the input), or `None` where the array takes the copying path
/// (strided, a batch, float grey, or a shape to be refused there).
pub fn resize_in_place(
    py: Python<'_>,
    resizer: &Resizer,
    obj: &Bound<'_, PyAny>,
    options: &ResizeOptions,
) -> Option<PyResult<Py<PyAny>>> {
    fn run<T: numpy::Element + bytemuck::Pod>(
        py: Python<'_>,
        resizer: &Resizer,
        a: &PyReadonlyArrayDyn<'_, T>,
        depth: Depth,
        options: &ResizeOptions,
    ) -> Option<PyResult<Py<PyAny>>> {
        let (h, w, c, shape) = match *a.shape() {
            [h, w] => (h, w, 1, Shape::Plane),
            [h, w, c] => (h, w, c, Shape::Image),
            _ => return None,
        };
        let channels = match c {
            1 => Channels::L,
            2 => Channels::La,
            3 => Channels::Rgb,
            4 => Channels::Rgba,
            _ => return None,
        };
        if h == 0 || w == 0 || u32::try_from(w).is_err() || u32::try_from(h).is_err() || depth == Depth::F32 && c < 3 {
            return None;
        }
        let bytes: &[u8] = bytemuck::cast_slice(a.as_slice().ok()?);
        let layout = Layout { channels, depth };
        let out = py.detach(|| resizer.resize_bytes(bytes, layout, (w, h), options));
        Some(out.map_err(crate::error).and_then(|img| Images { items: vec![Item { img, c }], shape }.into_array(py)))
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, u8>>() {
        run(py, resizer, &a, Depth::U8, options)
    } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, u16>>() {
        run(py, resizer, &a, Depth::U16, options)
    } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        run(py, resizer, &a, Depth::F32, options)
    } else {
        None
    }
}

/// A numpy array of `dims` holding `values`.
pub fn to_numpy<T: numpy::Element>(py: Python<'_>, values: Vec<T>, dims: &[usize]) -> PyResult<Py<PyAny>> {
    let a = ArrayD::from_shape_vec(IxDyn(dims), values)
        .map_err(|e| PyValueError::new_err(format!("array of shape {dims:?}: {e}")))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}
