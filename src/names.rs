//! Names a user types (filters, windows, Python keywords): the known name
//! nearest to a mistyped one, so that an error can say what was meant.

/// The candidate closest to `name` by edit distance (case-insensitive), if
/// it is close enough to be what was meant: at most a third of the longer
/// name's letters differ, and at least one letter is right.
///
/// ```
/// use nyquist::names::nearest;
/// assert_eq!(nearest("lancsoz3", ["lanczos3", "mitchell"]), Some("lanczos3"));
/// assert_eq!(nearest("bicubik", ["cubic", "bicubic"]), Some("bicubic"));
/// assert_eq!(nearest("zzz", ["cubic", "box"]), None);
/// ```
pub fn nearest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let name = name.to_ascii_lowercase();
    candidates
        .into_iter()
        .map(|c| (distance(&name, &c.to_ascii_lowercase()), c))
        .filter(|&(d, c)| d * 3 <= name.chars().count().max(c.chars().count()) && d < c.chars().count())
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// Levenshtein distance, with a swap of two neighbours counted as one edit
/// (the optimal string alignment distance): "lancsoz" is one swap from
/// "lanczos" plus nothing else.
fn distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut rows = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in rows.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in rows[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut d = (rows[i - 1][j] + 1).min(rows[i][j - 1] + 1).min(rows[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d = d.min(rows[i - 2][j - 2] + 1);
            }
            rows[i][j] = d;
        }
    }
    rows[a.len()][b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_counts_insertions_deletions_substitutions_and_swaps() {
        assert_eq!(distance("lanczos", "lanczos"), 0);
        assert_eq!(distance("lanczos", "lancsoz"), 2, "two substitutions");
        assert_eq!(distance("lanczos", "lanczso"), 1, "one swap");
        assert_eq!(distance("box", "bxo"), 1);
        assert_eq!(distance("", "box"), 3);
        assert_eq!(distance("mitchel", "mitchell"), 1);
    }

    #[test]
    fn the_closest_name_is_suggested_and_a_far_one_is_not() {
        assert_eq!(nearest("box", ["bix", "box"]), Some("box"));
        assert_eq!(nearest("qqqq", ["box", "sinc"]), None);
        assert_eq!(nearest("Mitchel", ["mitchell", "hermite"]), Some("mitchell"), "case does not count");
    }
}
