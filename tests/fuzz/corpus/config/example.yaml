ego:
  kind: ransac
  features: {kind: orb, max_features: 300}
filter:
  n_max: 8000
threads: 2
render: {panels: true}
eval: {iou: 0.5, classes: [1, 2]}
