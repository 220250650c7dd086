"""``equipose.so3`` — the SO(3) math core: rotations, Wigner-D, grids, readouts, distributions.

Pure PyTorch (no Lightning, no Hydra), batched over leading dimensions, float32 and float64,
CPU and CUDA. Conventions are e3nn's throughout:

- rotations are (..., 3, 3) matrices acting on column vectors;
- Euler angles are Y-X-Y, ``R = R_y(α) R_x(β) R_y(γ)`` (Z-Y-Z, the paper's, is offered too);
- quaternions are scalar-first ``(w, x, y, z)``;
- Wigner-D matrices are e3nn's real ones (``D¹(R) = R``), and the flat Wigner vector is the
  image2sphere layout: ``concat_l √(2l+1) · D^l(R)`` flattened row-major, length
  ``Σ_l (2l+1)²`` (455 for L = 6);
- the SO(3) HEALPix grid of level r has ``72 · 8^r`` rotations (image2sphere / IPDF).
"""

from ._checks import MAX_GRID_LEVEL, MAX_HEALPIX_LEVEL, check_level, check_lmax, check_rotations
from .distributions import grid_logits, grid_logsumexp, grid_probabilities, log_likelihood
from .grids import (
    GRID_KINDS,
    SO3Grid,
    nearest_grid_index,
    s2_healpix_grid,
    s2_healpix_resolution_deg,
    s2_near_identity_grid,
    so3_fibonacci_grid,
    so3_grid,
    so3_healpix_angles,
    so3_healpix_children,
    so3_healpix_grid,
    so3_healpix_nearest,
    so3_healpix_nested_angles,
    so3_healpix_nested_to_flat,
    so3_healpix_resolution_deg,
    so3_healpix_size,
    so3_near_identity_grid,
    so3_random_grid,
    so3_resolution_deg,
)
from .matrix_distributions import (
    matrix_fisher_log_density,
    matrix_fisher_log_normalizer,
    matrix_mode,
    proper_svd,
    rotation_laplace_log_density,
    rotation_laplace_log_normalizer,
)
from .product_grid import (ProductGridFactors, fourier_modes, product_grid_factors, score_at_angles, score_coefficients,
                           score_on_product_grid)
from .readout import (
    READOUT_METHODS,
    Readout,
    hierarchical_argmax,
    readout,
    readout_flat,
    readout_hierarchical,
    readout_refine,
)
from .rotations import (
    angles_to_matrix,
    axis_angle_to_matrix,
    euler_zyz_to_matrix,
    geodesic_distance,
    matrix_to_angles,
    matrix_to_axis_angle,
    matrix_to_euler_zyz,
    matrix_to_quaternion,
    matrix_to_rot6d,
    matrix_to_rotvec,
    project_to_so3,
    quaternion_to_matrix,
    random_rotations,
    rot6d_to_matrix,
    rotvec_to_matrix,
)
from .wigner import (
    flat_wigner,
    flat_wigner_from_angles,
    lmax_from_wigner_dim,
    rotation_from_wigner,
    spherical_harmonics_alpha_beta,
    split_wigner,
    wigner_blocks,
    wigner_dim,
)

__all__ = [
    # argument checks (one message naming the argument), and the HEALPix levels they allow
    "check_level", "check_lmax", "check_rotations", "MAX_HEALPIX_LEVEL", "MAX_GRID_LEVEL",
    # rotations
    "angles_to_matrix", "matrix_to_angles", "euler_zyz_to_matrix", "matrix_to_euler_zyz",
    "quaternion_to_matrix", "matrix_to_quaternion", "axis_angle_to_matrix", "matrix_to_axis_angle",
    "rotvec_to_matrix", "matrix_to_rotvec", "rot6d_to_matrix", "matrix_to_rot6d",
    "random_rotations", "geodesic_distance", "project_to_so3",
    # Wigner-D
    "wigner_dim", "lmax_from_wigner_dim", "flat_wigner", "flat_wigner_from_angles", "wigner_blocks",
    "split_wigner", "rotation_from_wigner", "spherical_harmonics_alpha_beta",
    "ProductGridFactors", "product_grid_factors", "fourier_modes", "score_coefficients", "score_at_angles",
    "score_on_product_grid",
    # grids
    "GRID_KINDS", "SO3Grid", "so3_grid", "s2_healpix_grid", "s2_healpix_resolution_deg", "so3_healpix_angles",
    "so3_healpix_grid", "so3_healpix_size", "so3_healpix_resolution_deg", "so3_resolution_deg",
    "so3_random_grid", "so3_fibonacci_grid", "s2_near_identity_grid", "so3_near_identity_grid",
    "so3_healpix_nested_angles", "so3_healpix_nested_to_flat", "so3_healpix_children", "so3_healpix_nearest",
    # readout and distributions
    "READOUT_METHODS", "Readout", "readout", "readout_flat", "readout_hierarchical", "readout_refine",
    "hierarchical_argmax", "grid_logits", "grid_probabilities", "grid_logsumexp", "nearest_grid_index",
    "log_likelihood",
    # matrix densities (the peers: matrix Fisher, rotation Laplace)
    "proper_svd", "matrix_mode", "matrix_fisher_log_normalizer", "matrix_fisher_log_density",
    "rotation_laplace_log_normalizer", "rotation_laplace_log_density",
]
