//! ballast-riccati (being written).
