name: joint   # eq. 1 + dist_weight (1.0) × the distribution loss on the level-3 grid: the schema's defaults
