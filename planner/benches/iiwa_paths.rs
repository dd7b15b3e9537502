//! Roadmap-like joint paths for one iiwa 14 (rad), shared by the time-scaling bench and
//! the toppra export example. All waypoints are inside the iiwa's joint limits.

/// Blend tolerance used for the benchmark paths (rad).
pub const TOLERANCE: f64 = 0.05;

/// `(name, waypoints)` of each benchmark path.
pub fn paths() -> Vec<(&'static str, Vec<Vec<f64>>)> {
    vec![
        (
            "straight",
            vec![
                vec![-1.2, 0.4, 0.0, -1.4, 0.0, 0.9, 0.0],
                vec![1.1, -0.3, 0.6, -0.6, 0.8, -0.4, 1.5],
            ],
        ),
        (
            "pick_place",
            vec![
                vec![0.0, 0.3, 0.0, -1.2, 0.0, 0.8, 0.0],
                vec![0.6, 0.5, -0.3, -1.0, 0.4, 0.6, 0.5],
                vec![1.2, 0.2, -0.1, -1.5, 0.2, 1.0, 1.2],
                vec![0.9, -0.2, 0.4, -1.1, -0.5, 0.7, 0.3],
            ],
        ),
        (
            "roadmap_8",
            vec![
                vec![0.0, 0.0, 0.0, -1.57, 0.0, 1.0, 0.0],
                vec![0.35, 0.25, -0.2, -1.4, 0.3, 1.1, 0.4],
                vec![0.7, 0.45, -0.35, -1.1, 0.55, 0.9, 0.9],
                vec![1.0, 0.3, -0.1, -0.9, 0.2, 0.6, 1.4],
                vec![0.8, -0.1, 0.3, -1.2, -0.3, 0.8, 1.0],
                vec![0.3, -0.35, 0.55, -1.6, -0.6, 1.2, 0.2],
                vec![-0.3, -0.2, 0.3, -1.8, -0.2, 1.4, -0.6],
                vec![-0.8, 0.15, 0.0, -1.3, 0.3, 1.0, -1.2],
            ],
        ),
    ]
}
