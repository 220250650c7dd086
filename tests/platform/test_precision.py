"""Mixed precision: the network autocasts, labels, targets, readouts and metrics do not."""

import lightning as L
import pytest
import torch
from torch.utils.data import DataLoader, Dataset

from equipose import so3
from equipose.platform.module import PoseModule


class _Rotations(Dataset):
    """Random images with random labels (sets of 3 equivalent rotations for ``sets``)."""

    def __init__(self, n=8, sets=False):
        g = torch.Generator().manual_seed(0)
        self.img = torch.rand(n, 3, 32, 32, generator=g)
        self.rot = so3.random_rotations(n, generator=g)
        self.sets = sets

    def __len__(self):
        return len(self.img)

    def __getitem__(self, i):
        item = {"img": self.img[i], "rot": self.rot[i], "cls": torch.tensor(0)}
        if self.sets:
            turn = so3.angles_to_matrix(torch.tensor([0.0, 2.1, 4.2]), torch.zeros(3), torch.zeros(3))
            item.update(rot_equiv=self.rot[i] @ turn, n_equiv=torch.tensor(3))
        return item


@pytest.mark.parametrize("loss,sets", [("mse", False), ("joint", True)])
def test_a_few_training_steps_and_a_test_under_bf16_mixed_on_the_cpu(loss, sets):
    torch.manual_seed(0)
    module = PoseModule(model=dict(backbone="resnet18", image_size=32, channels=8, lmax=2), loss={"name": loss, "level": 1},
                        class_names=("a",), readout={"method": "hierarchical", "level": 2})
    data = DataLoader(_Rotations(sets=sets), batch_size=4)
    trainer = L.Trainer(accelerator="cpu", precision="bf16-mixed", max_steps=3, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, limit_val_batches=0)
    trainer.fit(module, data)
    assert trainer.global_step == 3
    assert all(torch.isfinite(p).all() for p in module.parameters())
    trainer.test(module, data, verbose=False)
    assert 0.0 <= module.test_results["median_deg"] <= 180.0 and module.test_results["count"] == 8


def test_targets_are_full_precision_under_autocast():
    """The loss of a perfect prediction is 0 to float32 precision under bf16 autocast, where the
    target computed under autocast is not even built (bf16 matrices are no rotations to 1e-3)."""
    from equipose.nn.losses import WignerLoss

    rot = so3.random_rotations(4, generator=torch.Generator().manual_seed(3))
    psi = so3.flat_wigner(rot, 4)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        out = WignerLoss(4, "mse")(psi, rot)
        with pytest.raises(ValueError, match="rotation matrices"):  # the same target computed under autocast
            so3.flat_wigner(rot, 4)
    assert out.loss.dtype == torch.float32 and out.loss.item() < 1e-6
