# The LightningModule (equipose.platform.PoseModule), built from the other groups. class_names
# "auto" and the symmetric classes of a rendered set come from the DataModule at run time.
_target_: equipose.platform.PoseModule
model: ${model}
loss: ${loss}
readout: ${readout}
optimizer: ${optimizer}
scheduler: ${scheduler}
scheduler_interval: epoch
channels_last: ${equipose.on_gpu:${trainer.accelerator}}   # NHWC backbone on a GPU (trainer=gpu); false elsewhere
compile: false           # torch.compile the predictor when fitting starts (lever=compile; eager fallback per part)
class_names: ${dataset.class_names}
loglik_level: ${dataset.loglik_level}
data:
  dataset: ${dataset.name}
  label_frame: ${dataset.label_frame}
  normalize: ${oc.select:dataset.datamodule.normalize,none}
  channels: ${oc.select:dataset.datamodule.channels,null}
