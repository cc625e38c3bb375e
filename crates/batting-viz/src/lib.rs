//! Figures and the viewer (see issue 4).
