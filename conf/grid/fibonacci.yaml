kind: fibonacci
size: 2359296
