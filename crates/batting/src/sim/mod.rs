//! The experiment, simulated (Sec. V): world truth, throws, camera, estimator, planner in the loop, the arm, the true impact, outcomes.
