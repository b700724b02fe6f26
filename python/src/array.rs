//! numpy arrays to images and back: (H, W), (H, W, C) with C from 1 to 4,
//! or (N, H, W, C), of uint8, uint16 or float32, copied (so that strided
//! arrays work) into the layouts the Rust decoders produce.

use image::{DynamicImage, ImageBuffer};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyReadonlyArrayDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Samples of one dtype.
#[derive(Debug, Clone)]
enum Data {
    U8(Vec<u8>),
    U16(Vec<u16>),
    F32(Vec<f32>),
}

/// One image: `h × w × c` samples, row-major, channels last.
#[derive(Debug, Clone)]
struct Item {
    w: usize,
    h: usize,
    c: usize,
    data: Data,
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
#[derive(Debug, Clone)]
pub struct Images {
    items: Vec<Item>,
    shape: Shape,
}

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

/// Splits `samples` of an array of `shape` into images.
fn items<T: Copy>(shape: &[usize], samples: Vec<T>, wrap: fn(Vec<T>) -> Data) -> PyResult<(Vec<Item>, Shape)> {
    let (n, h, w, c, kind) = match *shape {
        [h, w] => (1, h, w, 1, Shape::Plane),
        [h, w, c] => (1, h, w, c, Shape::Image),
        [n, h, w, c] => (n, h, w, c, Shape::Batch),
        _ => return Err(shape_error(shape)),
    };
    if n == 0 || h == 0 || w == 0 || !(1..=4).contains(&c) {
        return Err(shape_error(shape));
    }
    if u32::try_from(w).is_err() || u32::try_from(h).is_err() {
        return Err(PyValueError::new_err(format!("img is {w}x{h}: each side must be below 2^32")));
    }
    let per = h * w * c;
    Ok((samples.chunks_exact(per).map(|s| Item { w, h, c, data: wrap(s.to_vec()) }).collect(), kind))
}

impl Images {
    /// The images of a numpy array.
    pub fn from_array(obj: &Bound<'_, PyAny>) -> PyResult<Images> {
        fn read<T: numpy::Element + Copy>(a: &PyReadonlyArrayDyn<'_, T>) -> (Vec<usize>, Vec<T>) {
            let v = a.as_array();
            (v.shape().to_vec(), v.iter().copied().collect())
        }
        let (items, shape) = if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, u8>>() {
            let (s, v) = read(&a);
            items(&s, v, Data::U8)?
        } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, u16>>() {
            let (s, v) = read(&a);
            items(&s, v, Data::U16)?
        } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f32>>() {
            let (s, v) = read(&a);
            items(&s, v, Data::F32)?
        } else {
            return Err(PyValueError::new_err(format!(
                "img must be a numpy array of uint8, uint16 or float32, got {}",
                dtype_of(obj)
            )));
        };
        Ok(Images { items, shape })
    }

    /// A decoded image, in its own channels.
    pub fn single(img: DynamicImage) -> Images {
        let item = Item::from_image(img, None);
        let shape = if item.c == 1 { Shape::Plane } else { Shape::Image };
        Images { items: vec![item], shape }
    }

    /// How many images.
    pub fn count(&self) -> usize {
        self.items.len()
    }

    /// Image `i` in the layout the decoders give that dtype and channel
    /// count (float grey is held as colour, as a float TIFF's is).
    pub fn image(&self, i: usize) -> DynamicImage {
        self.items[i].to_image()
    }

    /// The same arrays with `results` (one per image, in order) in place of
    /// the images, each in its input's channels.
    pub fn with_results(&self, results: Vec<DynamicImage>) -> Images {
        let items = self.items.iter().zip(results).map(|(item, img)| Item::from_image(img, Some(item.c))).collect();
        Images { items, shape: self.shape }
    }

    /// Every image of `arrays`, one after another.
    pub fn concat_for_batch(arrays: &[Images]) -> Images {
        Images { items: arrays.iter().flat_map(|a| a.items.iter().cloned()).collect(), shape: Shape::Batch }
    }

    /// Splits a [`Self::concat_for_batch`] result back into arrays shaped
    /// as `like`.
    pub fn split_like(self, like: &[Images]) -> Vec<Images> {
        let mut items = self.items.into_iter();
        like.iter().map(|l| Images { items: items.by_ref().take(l.items.len()).collect(), shape: l.shape }).collect()
    }

    /// One numpy array: a batch stacks its images (all the same size).
    pub fn into_array(self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let first = &self.items[0];
        let (h, w, c) = (first.h, first.w, first.c);
        let dims: Vec<usize> = match self.shape {
            Shape::Plane => vec![h, w],
            Shape::Image => vec![h, w, c],
            Shape::Batch => vec![self.items.len(), h, w, c],
        };
        macro_rules! stack {
            ($variant:ident) => {{
                let mut all = Vec::with_capacity(self.items.len() * h * w * c);
                for item in self.items {
                    match item.data {
                        Data::$variant(v) => all.extend(v),
                        _ => unreachable!("one dtype per array"),
                    }
                }
                to_numpy(py, all, &dims)
            }};
        }
        match first.data {
            Data::U8(_) => stack!(U8),
            Data::U16(_) => stack!(U16),
            Data::F32(_) => stack!(F32),
        }
    }
}

impl Item {
    fn to_image(&self) -> DynamicImage {
        let (w, h) = (self.w as u32, self.h as u32);
        let fits = "the sample count matches the shape";
        // Float grey (and grey + alpha) spread to colour.
        let spread = |v: &[f32], alpha: bool| -> Vec<f32> {
            let step = if alpha { 2 } else { 1 };
            v.chunks_exact(step)
                .flat_map(|p| if alpha { vec![p[0], p[0], p[0], p[1]] } else { vec![p[0]; 3] })
                .collect()
        };
        match (&self.data, self.c) {
            (Data::U8(v), 1) => DynamicImage::ImageLuma8(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
            (Data::U8(v), 2) => DynamicImage::ImageLumaA8(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
            (Data::U8(v), 3) => DynamicImage::ImageRgb8(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
            (Data::U8(v), _) => DynamicImage::ImageRgba8(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
            (Data::U16(v), 1) => DynamicImage::ImageLuma16(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
            (Data::U16(v), 2) => DynamicImage::ImageLumaA16(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
            (Data::U16(v), 3) => DynamicImage::ImageRgb16(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
            (Data::U16(v), _) => DynamicImage::ImageRgba16(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
            (Data::F32(v), 1) => DynamicImage::ImageRgb32F(ImageBuffer::from_raw(w, h, spread(v, false)).expect(fits)),
            (Data::F32(v), 2) => DynamicImage::ImageRgba32F(ImageBuffer::from_raw(w, h, spread(v, true)).expect(fits)),
            (Data::F32(v), 3) => DynamicImage::ImageRgb32F(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
            (Data::F32(v), _) => DynamicImage::ImageRgba32F(ImageBuffer::from_raw(w, h, v.clone()).expect(fits)),
        }
    }

    /// `img` as samples, with `channels` of them per pixel where given
    /// (float colour back to the grey it was spread from).
    fn from_image(img: DynamicImage, channels: Option<usize>) -> Item {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let (data, c) = match img {
            DynamicImage::ImageLuma8(b) => (Data::U8(b.into_raw()), 1),
            DynamicImage::ImageLumaA8(b) => (Data::U8(b.into_raw()), 2),
            DynamicImage::ImageRgb8(b) => (Data::U8(b.into_raw()), 3),
            DynamicImage::ImageRgba8(b) => (Data::U8(b.into_raw()), 4),
            DynamicImage::ImageLuma16(b) => (Data::U16(b.into_raw()), 1),
            DynamicImage::ImageLumaA16(b) => (Data::U16(b.into_raw()), 2),
            DynamicImage::ImageRgb16(b) => (Data::U16(b.into_raw()), 3),
            DynamicImage::ImageRgba16(b) => (Data::U16(b.into_raw()), 4),
            DynamicImage::ImageRgb32F(b) => (Data::F32(b.into_raw()), 3),
            other => (Data::F32(other.into_rgba32f().into_raw()), 4),
        };
        match (data, channels) {
            (Data::F32(v), Some(1)) if c == 3 => {
                Item { w, h, c: 1, data: Data::F32(v.chunks_exact(3).map(|p| p[0]).collect()) }
            }
            (Data::F32(v), Some(2)) if c == 4 => {
                Item { w, h, c: 2, data: Data::F32(v.chunks_exact(4).flat_map(|p| [p[0], p[3]]).collect()) }
            }
            (data, _) => Item { w, h, c, data },
        }
    }
}

/// A numpy array of `dims` holding `values`.
pub fn to_numpy<T: numpy::Element>(py: Python<'_>, values: Vec<T>, dims: &[usize]) -> PyResult<Py<PyAny>> {
    let a = ArrayD::from_shape_vec(IxDyn(dims), values)
        .map_err(|e| PyValueError::new_err(format!("array of shape {dims:?}: {e}")))?;
    Ok(a.into_pyarray(py).into_any().unbind())
}
