//! Dynamic Window Approach local planner of eqs. (9)-(12), reusable with any map and fleet
