//! Stiffness indices of MODEL §5 from K.
use super::eval::Indices;
use super::robot::Kind;
use nalgebra::Matrix3;

pub(crate) fn compute(_kind: Kind, _k: &Matrix3<f64>, _c: &mut Matrix3<f64>) -> Indices {
    todo!()
}
