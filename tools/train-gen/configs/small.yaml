# A small generator that trains on the tiny synthetic corpus in under 20 minutes on 2 CPU cores
# (the paper's architecture and improved-MeanFlow objective at 1/4 width and depth; 128-frame
# windows and 128-d latents as the paper's, so it runs through the same streaming generator).
profile: cpu
model:
  d_model: 64
  ff: 256
  heads: 4
  cross_layers: 1
  st_layers: 2
  audio_width: 64
train:
  batch_size: 16
  stride_tokens: 2
  lr: 0.001
  warmup_steps: 100
  max_steps: 4000
  milestones: [3000]
  gamma: 0.2
  ema_decay: 0.999
  checkpoint_every: 500
  log_every: 10
