"""Evaluate a checkpoint: python eval.py ckpt_path=PATH [dataset=...] (see conf/eval.yaml)."""

import hydra
from omegaconf import DictConfig

from equipose.platform.schema import register_configs

register_configs()


@hydra.main(version_base="1.3", config_path="conf", config_name="eval")
def main(cfg: DictConfig):
    from equipose.platform.cli import one_message_errors
    from equipose.platform.evaluation import evaluate

    return one_message_errors(evaluate)(cfg)


if __name__ == "__main__":
    from equipose.platform.cli import refuse_multirun_cfg

    refuse_multirun_cfg()
    main()
