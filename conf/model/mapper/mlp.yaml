# @package model
mapper: mlp
mapper_options:
  hidden: 512
