//! Occupancy, inflated obstacles and obstacle distance from parry2d shapes: the planning map of qosnav
