//! The one place that spreads independent work over threads: the runs of a scenario or a
//! study, and the files written for them.
//!
//! With the cargo feature `parallel` (on by default) the items go to rayon's thread pool;
//! without it they are processed one after another on the calling thread (for `wasm32`, or
//! where threads are unwanted). Either way every item is computed by the same code from the
//! same inputs, nothing is shared between items, and the results come back in the order of
//! the items, so both builds give the same results bit for bit.

#[cfg(feature = "parallel")]
use rayon::prelude::*;

/// `f` applied to every item of `items`, the results in the order of `items`.
///
/// ```
/// let squares = deadzone::parallel::map(&[1, 2, 3], |x| x * x);
/// assert_eq!(squares, vec![1, 4, 9]);
/// ```
pub fn map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
    each(items).map(f).collect()
}

/// `f` applied to every item of `items` until one fails: the results in the order of
/// `items`, or the error of a failed item. Once an item has failed, the items not yet
/// started are skipped (in parallel, as soon as the other threads see it); several may then
/// have failed, and which of their errors is returned is not specified (one after another
/// it is the first).
///
/// ```
/// let all = deadzone::parallel::try_map(&[1, 2, 3], |&x| Ok::<_, String>(x + 1));
/// assert_eq!(all, Ok(vec![2, 3, 4]));
/// let one = deadzone::parallel::try_map(&[1, -2, 3], |&x| {
///     if x < 0 { Err(format!("{x} is negative")) } else { Ok(x) }
/// });
/// assert_eq!(one, Err("-2 is negative".to_string()));
/// ```
pub fn try_map<T: Sync, R: Send, E: Send>(
    items: &[T],
    f: impl Fn(&T) -> Result<R, E> + Sync + Send,
) -> Result<Vec<R>, E> {
    each(items).map(f).collect()
}

/// `a()` and `b()`, side by side on rayon's pool (or one after the other): both results.
///
/// ```
/// let (a, b) = deadzone::parallel::join(|| 1 + 1, || "two");
/// assert_eq!((a, b), (2, "two"));
/// ```
pub fn join<RA: Send, RB: Send>(
    a: impl FnOnce() -> RA + Send,
    b: impl FnOnce() -> RB + Send,
) -> (RA, RB) {
    #[cfg(feature = "parallel")]
    return rayon::join(a, b);
    #[cfg(not(feature = "parallel"))]
    return (a(), b());
}

/// The items, on rayon's pool.
#[cfg(feature = "parallel")]
fn each<T: Sync>(items: &[T]) -> rayon::slice::Iter<'_, T> {
    items.par_iter()
}

/// The items, one after another.
#[cfg(not(feature = "parallel"))]
fn each<T>(items: &[T]) -> std::slice::Iter<'_, T> {
    items.iter()
}
