//! Steady state of the towed system at constant speed (vertical plane).
