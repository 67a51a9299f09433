//! ballast-dynamics (being written).
