import json

from equipose.bench.__main__ import main
from equipose.bench.train import PARTS


def test_train_profile_times_every_part_of_the_configured_model(capsys):
    args = ["train", "--json", "--experiment", "none", "--steps", "2", "--override", "model/backbone=resnet18",
            "image_size=32", "batch_size=4", "model.channels=16", "lmax=2", "paths.data_dir=/nonexistent"]
    assert main(args) == 0
    r = json.loads(capsys.readouterr().out)
    assert (r["backbone"], r["image_size"], r["batch_size"], r["data_on_disk"]) == ("resnet18", 32, 4, False)
    assert set(r["seconds"]) == set(PARTS) and set(r["share"]) == set(PARTS) - {"data"}
    assert abs(sum(r["share"].values()) - 1) < 1e-9 and all(r["seconds"][k] > 0 for k in ("backbone", "mapper", "backward"))
    assert abs(r["images_per_second"] - 4 / r["step_seconds"]) < 1e-9
