"""Reference rows transcribed from the paper (Lee & Cho, NeurIPS 2024), for reports to print
beside ours. Setting of these ablations: ModelNet10-SO(3), 20 training views per CAD model,
ResNet-50 backbone; metrics Acc@15°, Acc@30° and the median rotation error (class means)."""

PAPER_TABLES = {
    "parametrization": {
        "caption": "Table 3: output parametrizations",
        "key": "model/head",
        "rows": {"wigner": (0.6807, 0.6956, 22.27), "euler": (0.0010, 0.0072, 132.56), "quaternion": (0.0510, 0.1629, 75.95),
                 "axis_angle": (0.0124, 0.0815, 88.66), "rotmat": (0.3909, 0.5682, 37.54)},
    },
    "loss": {
        "caption": "Table 4: loss functions",
        "key": "loss",
        "rows": {"mse": (0.6807, 0.6956, 22.27), "l1": (0.6796, 0.6933, 22.12), "huber": (0.6710, 0.6873, 19.26),
                 "cosine": (0.4414, 0.4978, 64.29), "geodesic": (0.0009, 0.0071, 132.65)},
    },
    "equivariant": {
        "caption": "Table 5 (first group): without the SO(3)-equivariant layers",
        "key": "model.equivariant",
        "rows": {"true": (0.6807, 0.6956, 22.27), "false": (0.1056, 0.1308, 149.25)},
    },
    "grid_type": {
        "caption": "Table 5 (second group): SO(3) grid at inference",
        "key": "grid",
        "rows": {"healpix": (0.6807, 0.6956, 22.27), "random": (0.6797, 0.6946, 22.16), "fibonacci": (0.6785, 0.6932, 22.15)},
    },
}
COLUMNS = ("acc15", "acc30", "median_deg")
