//! Small fixed-size linear algebra for the pose kernel.
