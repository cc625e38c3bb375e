//! Camera model: pinhole with Brown-Conrady lens distortion, looking at the plane of flight (Sec. V).
