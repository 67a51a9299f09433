//! ballast-multirotor (being written).
