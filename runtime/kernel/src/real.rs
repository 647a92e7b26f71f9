//! The floating-point types kernels are generic over.

use std::fmt::{Debug, Display};

/// `f32` or `f64`. Generated kernels use only these operations, each of which is
/// the type's own inherent method, so an `f64` kernel computes exactly what the
/// reference interpreter computes.
pub trait Real: num_traits::Float + Default + Debug + Display + Send + Sync + 'static {
    /// Name for reports: `"f32"` or `"f64"`.
    const NAME: &'static str;
    /// A literal of the model file, rounded to this type.
    fn lit(x: f64) -> Self;
    /// The value as `f64` (exact for both types), for checks and output.
    fn as_f64(self) -> f64;
}

impl Real for f64 {
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn as_f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn as_f64(self) -> f64 {
        self as f64
    }
}
