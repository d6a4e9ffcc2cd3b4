# A small RVQ-VAE that trains in minutes on 2 CPU cores: 4000 steps on the tiny synthetic corpus
# (15 min of clips) in under 6 minutes (docs/training.md).
# Latents stay 128-d (the generator's token size); width 64 and short windows keep steps fast.
# 16 windows x 16 tokens = 256 vectors per step for 128 codes per stage: about 2 per code, so the
# dead-code threshold of 1 resets only starving codes. Windows start every 2 frames: the held-out
# error is limited by how much motion the tokenizer has seen, not by steps.
# One torch thread: these small convolutions run faster on one thread (~190 windows/s) than on
# two (~135), and the batch-assembly workers use the other core.
profile: cpu
model:
  width: 64
  codebook_size: 128
train:
  window: 64
  stride: 2
  batch_size: 16
  lr: 0.001
  warmup_steps: 100
  max_steps: 4000
  milestones: [3200]
  gamma: 0.2
  checkpoint_every: 500
  log_every: 10
  threads: 1
