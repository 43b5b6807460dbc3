//! A timed sequence of positions with optional orientations.
