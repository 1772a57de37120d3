"""Shared setup of the hmp.rl tests: one torch thread (DESIGN.md §8; small nets are slower on more)."""

import torch

torch.set_num_threads(1)
