//! The [`Vertex`] trait: a variable living on a manifold, and the built-in vector vertices.

use std::any::Any;

use crate::math::SVector;

/// A variable of the optimization: a point on a manifold with a tangent space of
/// dimension [`Vertex::DIM`].
///
/// The optimizer never looks inside a vertex: it only moves it along its tangent
/// space with [`Vertex::oplus`] (the retraction, g2o's `oplusImpl`).
/// Vertices are cloned once when an optimizer [`crate::Workspace`] is built (for
/// step rollback and numeric differentiation), never per iteration, so `Clone`
/// should not allocate if the vertex is used in a hot loop.
///
/// # Examples
///
/// ```
/// use graphopt::Vertex;
///
/// /// A positive scale, parameterized by its logarithm.
/// #[derive(Clone, Debug)]
/// struct Scale(f64);
///
/// impl Vertex for Scale {
///     const DIM: usize = 1;
///     fn oplus(&mut self, delta: &[f64]) {
///         self.0 *= delta[0].exp();
///     }
/// }
/// ```
pub trait Vertex: Clone + Send + Sync + 'static {
    /// The dimension of the tangent space (the number of columns of its Jacobian blocks).
    const DIM: usize;

    /// Moves the vertex by the tangent vector `delta` (`delta.len() == DIM`).
    fn oplus(&mut self, delta: &[f64]);
}

/// R^N with ordinary addition: `nalgebra::Vector3<f64>` etc. are vertices.
impl<const N: usize> Vertex for SVector<f64, N> {
    const DIM: usize = N;
    fn oplus(&mut self, delta: &[f64]) {
        for (x, d) in self.iter_mut().zip(delta) {
            *x += d;
        }
    }
}

/// The object-safe face of [`Vertex`] that the graph stores.
pub(crate) trait DynVertex: Any + Send + Sync {
    fn dim(&self) -> usize;
    fn oplus_dyn(&mut self, delta: &[f64]);
    fn copy_from(&mut self, other: &dyn DynVertex);
    fn clone_box(&self) -> Box<dyn DynVertex>;
    fn type_name(&self) -> &'static str;
}

impl<V: Vertex> DynVertex for V {
    fn dim(&self) -> usize {
        V::DIM
    }
    fn oplus_dyn(&mut self, delta: &[f64]) {
        self.oplus(delta);
    }
    fn copy_from(&mut self, other: &dyn DynVertex) {
        let other: &dyn Any = other;
        if let Some(other) = other.downcast_ref::<V>() {
            self.clone_from(other);
        } else {
            debug_assert!(false, "copy_from between vertices of different types");
        }
    }
    fn clone_box(&self) -> Box<dyn DynVertex> {
        Box::new(self.clone())
    }
    fn type_name(&self) -> &'static str {
        std::any::type_name::<V>()
    }
}

impl std::fmt::Debug for dyn DynVertex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.type_name())
    }
}
