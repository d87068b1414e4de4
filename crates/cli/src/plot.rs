//! SVG plots (plotters, no system fonts).
