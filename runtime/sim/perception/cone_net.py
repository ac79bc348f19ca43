"""The cone detector's network: a small fully convolutional CNN scoring every pixel as cone or
not (dilated 3x3 convolutions: a 15-pixel receptive field, about 2.4k weights, ~3 ms a frame)."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

CHANNELS = (8, 12, 12)


class ConeNet(nn.Module):
    """RGB image (N, 3, H, W) in [0, 1] -> cone logits (N, H, W)."""

    def __init__(self, channels: tuple[int, ...] = CHANNELS) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        previous = 3
        for i, width in enumerate(channels):
            dilation = 2**i
            layers += [
                nn.Conv2d(previous, width, 3, padding=dilation, dilation=dilation),
                nn.ReLU(),
            ]
            previous = width
        layers.append(nn.Conv2d(previous, 1, 1))
        self.layers = nn.Sequential(*layers)

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.layers(images - 0.5).squeeze(1)


def to_tensor(rgb: np.ndarray) -> torch.Tensor:
    """(H, W, 3) uint8 or (N, H, W, 3) -> float (N, 3, H, W) in [0, 1]."""
    array = np.asarray(rgb, dtype=np.float32) / 255.0
    if array.ndim == 3:
        array = array[None]
    return torch.from_numpy(np.ascontiguousarray(array.transpose(0, 3, 1, 2)))
