//! Motion estimation: an extended Kalman filter over the flying object's state (Sec. V, Algorithm 1 lines 2-3).
