// Maps a tap index to the index it reads on an axis of length n, as
// EdgeMode::map does on the CPU (EDGE: 0 in range, 1 clamp, 2 reflect
// half-sample symmetric, 3 wrap).
fn map_edge(j: i32, n: i32) -> i32 {
    if (EDGE == 1u) {
        return clamp(j, 0, n - 1);
    } else if (EDGE == 2u) {
        let p = 2 * n;
        var m = j % p;
        if (m < 0) { m = m + p; }
        if (m >= n) { m = p - 1 - m; }
        return m;
    } else if (EDGE == 3u) {
        var m = j % n;
        if (m < 0) { m = m + n; }
        return m;
    }
    return j;
}
