"""The PyBullet digital twin: world, Kinova model, camera, stacked piles with ground truth, datasets,
and twin implementations of the robot protocols."""
