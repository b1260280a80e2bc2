//! slew
