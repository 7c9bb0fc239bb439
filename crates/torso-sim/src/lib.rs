//! Simulators for torso: the cart / inverted-pendulum coupling model of the paper's Appendix
//! (stiffness selection) and, later, a rider-in-the-loop course.
