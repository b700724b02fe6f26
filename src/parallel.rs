//! Rows of an output spread over the cores: the one threading helper of
//! the f64 reference and the exact zone plate, kept below both.

/// Runs `f(row_index, row)` over the rows of `out` on all cores.
pub(crate) fn par_rows<T: Send>(out: &mut [T], width: usize, f: impl Fn(usize, &mut [T]) + Sync) {
    if width == 0 || out.is_empty() {
        return;
    }
    let rows = out.len() / width;
    // Small jobs (stream tiles) cost less than the threads would.
    if out.len() < 1 << 14 {
        for (y, row) in out.chunks_mut(width).enumerate() {
            f(y, row);
        }
        return;
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let per = rows.div_ceil(threads).max(1);
    std::thread::scope(|s| {
        for (chunk_i, chunk) in out.chunks_mut(per * width).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (k, row) in chunk.chunks_mut(width).enumerate() {
                    f(chunk_i * per + k, row);
                }
            });
        }
    });
}
