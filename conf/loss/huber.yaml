name: huber   # delta (1.0) and the weights: the schema's defaults (equipose/platform/schema.py)
