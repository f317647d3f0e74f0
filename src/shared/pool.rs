//! Large buffers kept between the samples of a run, so that each sample does not allocate them
//! afresh: a fresh allocation of megabytes is mapped from the system and costs a page fault
//! (and the zeroing of a page) per 4 KiB on first touch, every sample again. A [`Pool`] holds
//! the buffers given back, at most as many as were in use at once (one per thread); a user
//! overwrites what it takes, so the results do not depend on which buffer it gets.

use std::sync::Mutex;

/// Buffers of one kind given back for reuse; shared by the threads of a campaign.
#[derive(Debug)]
pub struct Pool<T>(Mutex<Vec<T>>);

impl<T> Default for Pool<T> {
    fn default() -> Self {
        Self(Mutex::new(Vec::new()))
    }
}

/// A clone starts empty (the buffers stay with the original).
impl<T> Clone for Pool<T> {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl<T> Pool<T> {
    /// A buffer given back before, if any.
    pub fn take(&self) -> Option<T> {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).pop()
    }

    /// Gives a buffer back.
    pub fn put(&self, v: T) {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push(v);
    }

    /// A buffer for one use, given back when the lease is dropped: `make` gets the buffer given
    /// back before, if any, and returns the one to use (it, or a new one when it does not fit).
    pub fn lease(&self, make: impl FnOnce(Option<T>) -> T) -> Lease<'_, T> {
        Lease {
            pool: self,
            item: Some(make(self.take())),
        }
    }
}

/// A buffer of a [`Pool`] in use ([`Pool::lease`]).
#[derive(Debug)]
pub struct Lease<'a, T> {
    pool: &'a Pool<T>,
    item: Option<T>,
}

impl<T> std::ops::Deref for Lease<'_, T> {
    type Target = T;
    fn deref(&self) -> &T {
        self.item
            .as_ref()
            .expect("a lease holds its buffer until dropped")
    }
}

impl<T> std::ops::DerefMut for Lease<'_, T> {
    fn deref_mut(&mut self) -> &mut T {
        self.item
            .as_mut()
            .expect("a lease holds its buffer until dropped")
    }
}

impl<T> Drop for Lease<'_, T> {
    fn drop(&mut self) {
        if let Some(v) = self.item.take() {
            self.pool.put(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pool_returns_what_was_given_back_and_a_clone_starts_empty() {
        let p: Pool<Vec<f64>> = Pool::default();
        assert!(p.take().is_none());
        p.put(vec![1.0; 3]);
        assert!(p.clone().take().is_none());
        assert_eq!(p.take(), Some(vec![1.0; 3]));
        assert!(p.take().is_none());
        {
            let mut l = p.lease(|old| old.unwrap_or_else(|| vec![0.0; 2]));
            l[1] = 2.0;
        }
        let l = p.lease(|old| old.expect("given back"));
        assert_eq!(*l, vec![0.0, 2.0]);
    }
}
