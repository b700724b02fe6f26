//! The caches every GPU route shares: compute pipelines, built once per
//! key, and device copies of weight tables, the most recently used kept.
//! A batch of same-sized images then builds and uploads everything once.

use std::collections::HashMap;
use std::hash::Hash;
use std::sync::{Arc, Mutex, OnceLock};

use super::GpuError;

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

/// [`Pipelines`] whose builds run on threads of their own.
pub(crate) struct SpawnedPipelines<K> {
    map: Mutex<HashMap<K, Pending>>,
}

/// A pipeline that is built, or being built on a thread of its own: a job
/// that needs two new pipelines compiles them at once (on lavapipe each
/// build keeps a core busy).
#[derive(Debug, Clone)]
pub(crate) struct Pending(Arc<OnceLock<Result<wgpu::ComputePipeline, String>>>);

impl Pending {
    /// Waits for the build; one that panicked (a validation error) gives
    /// its message.
    pub fn wait(&self) -> Result<(), GpuError> {
        match self.0.wait() {
            Ok(_) => Ok(()),
            Err(m) => Err(GpuError::Wgpu { stage: "building a pipeline", message: m.clone() }),
        }
    }

    /// The pipeline, if its build has finished and succeeded.
    pub fn ready(&self) -> Option<&wgpu::ComputePipeline> {
        self.0.get().and_then(|r| r.as_ref().ok())
    }
}

impl<K: Hash + Eq> SpawnedPipelines<K> {
    pub fn new() -> SpawnedPipelines<K> {
        SpawnedPipelines { map: Mutex::new(HashMap::new()) }
    }

    /// The pipeline of `key`, its build started on a new thread the first
    /// time; [`Pending::wait`] before use.
    pub fn spawn(&self, key: K, build: impl FnOnce() -> wgpu::ComputePipeline + Send + 'static) -> Pending {
        let mut map = self.map.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(p) = map.get(&key) {
            return p.clone();
        }
        let pending = Pending(Arc::new(OnceLock::new()));
        map.insert(key, pending.clone());
        // The build sits in a slot that the thread takes; where no thread
        // can be started, it is still there and runs here.
        let slot = Arc::new(Mutex::new(Some(build)));
        let run = |slot: &Mutex<Option<_>>, cell: &Pending| {
            let Some(build) = slot.lock().unwrap_or_else(|p| p.into_inner()).take() else { return };
            let built = std::panic::catch_unwind(std::panic::AssertUnwindSafe(build)).map_err(|e| {
                e.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "the pipeline build panicked".into())
            });
            let _ = cell.0.set(built);
        };
        let (theirs, cell) = (slot.clone(), pending.clone());
        let spawned = std::thread::Builder::new().name("nyquist pipeline".into()).spawn(move || run(&theirs, &cell));
        if spawned.is_err() {
            run(&slot, &pending);
        }
        pending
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
    fn a_pipeline_build_that_panics_is_an_error_not_a_hang_and_runs_once() {
        let p: SpawnedPipelines<u32> = SpawnedPipelines::new();
        let builds = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let b = builds.clone();
        let first = p.spawn(7, move || {
            b.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            panic!("no entry point pass_x")
        });
        let again = p.spawn(7, || unreachable!("a key is built once"));
        for pending in [first, again] {
            match pending.wait() {
                Err(GpuError::Wgpu { message, .. }) => assert!(message.contains("pass_x"), "{message}"),
                other => panic!("expected the build's message, got {other:?}"),
            }
            assert!(pending.ready().is_none());
        }
        assert_eq!(builds.load(std::sync::atomic::Ordering::SeqCst), 1);
    }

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
