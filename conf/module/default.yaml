# The LightningModule (equipose.platform.PoseModule), built from the other groups. class_names
# "auto" and the symmetric classes of a rendered set come from the DataModule at run time.
_target_: equipose.platform.PoseModule
model: ${model}
loss: ${loss}
readout: ${readout}
optimizer: ${optimizer}
scheduler: ${scheduler}
scheduler_interval: epoch
channels_last: true      # NHWC backbone: 1.12× the images/s of the demo, 1.14× at the paper's ResNet-50 224² on the CPU (README); a layout, the same numbers
compile: false           # torch.compile the predictor when fitting starts (lever=compile; eager fallback per part)
class_names: ${dataset.class_names}
loglik_level: ${dataset.loglik_level}
data:
  dataset: ${dataset.name}
  label_frame: ${dataset.label_frame}
  normalize: ${oc.select:dataset.datamodule.normalize,none}
  channels: ${oc.select:dataset.datamodule.channels,null}
