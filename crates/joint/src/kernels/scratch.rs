//! Reusable scratch buffers for the `&self` methods of a [`Cost`](crate::Cost).

use std::sync::Mutex;

/// A scratch value lent to one caller at a time: [`Reuse::with`] hands out
/// the stored value, or a fresh one when another thread holds it (so the
/// owner stays `Sync` and never blocks). Cloning gives an empty store.
pub(crate) struct Reuse<T>(Mutex<Option<T>>);

impl<T> Reuse<T> {
    /// An empty store.
    pub(crate) fn new() -> Self {
        Self(Mutex::new(None))
    }

    /// Runs `f` on the stored value (created by `make` the first time).
    pub(crate) fn with<R>(&self, make: impl FnOnce() -> T, f: impl FnOnce(&mut T) -> R) -> R {
        match self.0.try_lock() {
            Ok(mut guard) => f(guard.get_or_insert_with(make)),
            Err(_) => f(&mut make()),
        }
    }
}

impl<T> Clone for Reuse<T> {
    fn clone(&self) -> Self {
        Self::new()
    }
}

impl<T> std::fmt::Debug for Reuse<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Reuse")
    }
}
