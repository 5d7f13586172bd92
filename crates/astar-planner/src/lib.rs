//! Shortest-path (A*) global planner: the benchmark of qosnav
