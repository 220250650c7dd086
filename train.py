"""Train a pose predictor: python train.py [group=choice ...] [key=value ...] (see conf/train.yaml)."""

import hydra
from omegaconf import DictConfig

from equipose.platform.schema import register_configs

register_configs()


@hydra.main(version_base="1.3", config_path="conf", config_name="train")
def main(cfg: DictConfig):
    from equipose.platform.cli import one_message_errors
    from equipose.platform.training import train

    return one_message_errors(train)(cfg)


if __name__ == "__main__":
    from equipose.platform.cli import refuse_multirun_cfg

    refuse_multirun_cfg()
    main()
