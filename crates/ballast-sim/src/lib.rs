//! ballast-sim: simulation core, scenarios, reproduction of the paper, plotting and I/O
//! for the `ballast` command (being written).
