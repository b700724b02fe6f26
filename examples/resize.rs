//! The library in five lines: resize a photo on the GPU (or the f64 CPU
//! reference where there is no adapter), with `nyquist resize`'s defaults.
//!
//! `cargo run --example resize -- IN OUT WIDTH`, for example
//! `cargo run --example resize -- assets/chelsea.png out/chelsea-200.png 200`.

use nyquist::{ResizeOptions, Resizer};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, output, width] = args.as_slice() else {
        return Err("usage: resize IN OUT WIDTH".into());
    };
    let width: usize = width.parse().map_err(|_| format!("WIDTH must be a positive integer, got {width}"))?;
    let resizer = Resizer::new();
    let photo = image::open(input)?;
    let small = resizer.resize(&photo, &ResizeOptions::width(width))?;
    small.save(output)?;
    println!("{input} -> {output}: {}x{} on {}", small.width(), small.height(), resizer.describe());
    Ok(())
}
