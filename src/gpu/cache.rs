//! The caches every GPU route shares: compute pipelines, built once per
//! key, and device copies of weight tables, the most recently used kept.
//! A batch of same-sized images then builds and uploads everything once.

use std::collections::HashMap;
use std::hash::Hash;
use std::sync::Mutex;

/// Device tables a route keeps, most recent last: a batch reuses one or two
/// sizes, and a changing size every call stays bounded.
pub(crate) const TABLE_CACHE: usize = 16;

/// Pipelines by key (entry point and constants), built on first use.
pub(crate) struct Pipelines<K> {
    map: Mutex<HashMap<K, wgpu::ComputePipeline>>,
}

impl<K: Hash + Eq> Pipelines<K> {
    pub fn new() -> Pipelines<K> {
        Pipelines { map: Mutex::new(HashMap::new()) }
    }

    /// The pipeline of `key`, built by `build` the first time.
    pub fn get(&self, key: K, build: impl FnOnce() -> wgpu::ComputePipeline) -> wgpu::ComputePipeline {
        let mut map = self.map.lock().unwrap_or_else(|p| p.into_inner());
        map.entry(key).or_insert_with(build).clone()
    }
}

/// Values (device tables) by key, the last [`TABLE_CACHE`] used kept.
pub(crate) struct Tables<K, V> {
    entries: Mutex<Vec<(K, V)>>,
}

impl<K: PartialEq, V: Clone> Tables<K, V> {
    pub fn new() -> Tables<K, V> {
        Tables { entries: Mutex::new(Vec::new()) }
    }

    /// The value of `key`, made by `build` on a miss. `key` `None` (a
    /// table with no identity) is built every time and not kept.
    pub fn get<E>(&self, key: Option<K>, build: impl FnOnce() -> Result<V, E>) -> Result<V, E> {
        let Some(key) = key else { return build() };
        let mut entries = self.entries.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(i) = entries.iter().position(|(k, _)| *k == key) {
            let hit = entries.remove(i);
            let value = hit.1.clone();
            entries.push(hit);
            return Ok(value);
        }
        let value = build()?;
        if entries.len() >= TABLE_CACHE {
            entries.remove(0);
        }
        entries.push((key, value.clone()));
        Ok(value)
    }

    /// How many values are kept.
    pub fn len(&self) -> usize {
        self.entries.lock().map_or(0, |e| e.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_keep_the_most_recently_used_and_build_each_once() {
        let t: Tables<u32, u32> = Tables::new();
        let mut builds = 0;
        for k in 0..TABLE_CACHE as u32 {
            t.get::<()>(Some(k), || {
                builds += 1;
                Ok(k * 10)
            })
            .unwrap();
        }
        // A hit moves 0 to the back; a new key then evicts 1, the oldest.
        assert_eq!(t.get::<()>(Some(0), || unreachable!()), Ok(0));
        t.get::<()>(Some(99), || Ok(990)).unwrap();
        assert_eq!(t.len(), TABLE_CACHE);
        assert_eq!(t.get::<()>(Some(0), || unreachable!()), Ok(0));
        assert_eq!(t.get::<()>(Some(1), || Ok(11)), Ok(11), "1 was evicted and is built again");
        assert_eq!(builds, TABLE_CACHE);
        // No identity: built every time, never kept.
        assert_eq!(t.get::<()>(None, || Ok(7)), Ok(7));
        assert_eq!(t.get::<()>(None, || Ok(8)), Ok(8));
        assert_eq!(t.len(), TABLE_CACHE);
        assert_eq!(t.get(Some(5), || Err("no")), Ok(50));
        assert_eq!(t.get(Some(123), || Err("failed builds are not kept")), Err("failed builds are not kept"));
    }
}
