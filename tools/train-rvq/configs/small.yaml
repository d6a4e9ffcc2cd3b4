# A small RVQ-VAE that trains in minutes on 2 CPU cores (1800 steps on the tiny synthetic corpus: under 10 min).
# Latents stay 128-d (the generator's token size); width 64 and short windows keep steps fast.
# 32 windows x 8 tokens = 256 vectors per step for 128 codes per stage: about 2 per code, so the
# dead-code threshold of 1 resets only starving codes.
profile: cpu
model:
  width: 64
  codebook_size: 128
train:
  window: 64
  stride: 8
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  max_steps: 2400
  milestones: [1900]
  gamma: 0.2
  checkpoint_every: 500
  log_every: 10
