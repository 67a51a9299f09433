//! ballast-control (being written).
