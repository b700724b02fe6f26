// The values of EDGE: how a tap index outside the axis is mapped.
const EDGE_IN_RANGE: u32 = 0u; // no mapping: the host's taps are in range
const EDGE_CLAMP: u32 = 1u;
const EDGE_REFLECT: u32 = 2u;  // half-sample symmetric
const EDGE_WRAP: u32 = 3u;

// Maps a tap index to the index it reads on an axis of length n, as
// EdgeMode::map does on the CPU.
fn map_edge(j: i32, n: i32) -> i32 {
    if (EDGE == EDGE_CLAMP) {
        return clamp(j, 0, n - 1);
    } else if (EDGE == EDGE_REFLECT) {
        let p = 2 * n;
        var m = j % p;
        if (m < 0) { m = m + p; }
        if (m >= n) { m = p - 1 - m; }
        return m;
    } else if (EDGE == EDGE_WRAP) {
        var m = j % n;
        if (m < 0) { m = m + n; }
        return m;
    }
    return j;
}
