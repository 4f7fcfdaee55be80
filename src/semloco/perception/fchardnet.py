"""FCHarDNet-70, the paper's segmentation network, written from its architecture facts.

Encoder: a four-convolution stem (3×3 s2 → 16, 3×3 → 24, 3×3 s2 → 32, 3×3 → 48, so features
start at 1/4 resolution), then five HarDBlocks (growth rates 10, 16, 18, 24, 32; 4, 4, 8, 8, 8
layers; channel multiplier 1.7), each followed by a 1×1 transition (64, 96, 160, 224, 320) and,
but for the last, 2×2 average pooling. In a HarDBlock, layer k takes the outputs of layers
k − 2^i for every 2^i dividing k (layer 0 is the block input), and the block outputs its odd
layers plus its last. Decoder: four stages of bilinear upsampling to the matching encoder
block, concatenation with that block's output, a 1×1 convolution halving the channels and a
HarDBlock; the last stage's 48 channels at 1/4 resolution are the *semantic embedding* the
speed policy learns on; a 1×1 convolution maps them to class logits.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F  # noqa: N812  (the PyTorch convention)

GROWTH_RATES = (10, 16, 18, 24, 32)
BLOCK_LAYERS = (4, 4, 8, 8, 8)
TRANSITION_WIDTHS = (64, 96, 160, 224, 320)
STEM_WIDTHS = (16, 24, 32, 48)
CHANNEL_MULTIPLIER = 1.7


class ConvBnRelu(nn.Sequential):
    """k×k convolution (no bias), batch norm, ReLU."""

    def __init__(self, cin: int, cout: int, kernel: int = 3, stride: int = 1):
        super().__init__(
            nn.Conv2d(cin, cout, kernel, stride, kernel // 2, bias=False),
            nn.BatchNorm2d(cout),
            nn.ReLU(inplace=True),
        )


def hard_links(layer: int, growth: int, multiplier: float, base_channels: int) -> tuple[list[int], int, int]:
    """Links, output width and input width of HarDBlock layer ``layer`` (1-based).

    Layer k links to k − 2^i for each 2^i dividing k; every link beyond the first multiplies its
    width by ``multiplier`` (rounded to an even number). Layer 0 is the block input.
    """
    links, out = [], float(growth)
    for i in range(10):
        step = 2**i
        if layer % step == 0 and layer - step >= 0:
            links.append(layer - step)
            if i > 0:
                out *= multiplier
    out_ch = int(int(out + 1) / 2) * 2
    in_ch = 0
    for k in links:
        in_ch += base_channels if k == 0 else hard_links(k, growth, multiplier, base_channels)[1]
    return links, out_ch, in_ch


class HarDBlock(nn.Module):
    """A harmonic densely connected block (see the module docstring)."""

    def __init__(self, cin: int, growth: int, multiplier: float, n_layers: int):
        super().__init__()
        self.links, widths, layers = [], [cin], []
        for k in range(1, n_layers + 1):
            links, out_ch, in_ch = hard_links(k, growth, multiplier, cin)
            self.links.append(links)
            layers.append(ConvBnRelu(in_ch, out_ch))
            widths.append(out_ch)
        self.layers = nn.ModuleList(layers)
        self.kept = [k for k in range(1, n_layers + 1) if k == n_layers or k % 2 == 1]
        self.out_channels = sum(widths[k] for k in self.kept)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        outputs = [x]
        for links, layer in zip(self.links, self.layers, strict=True):
            inp = outputs[links[0]] if len(links) == 1 else torch.cat([outputs[k] for k in links], 1)
            outputs.append(layer(inp))
        return torch.cat([outputs[k] for k in self.kept], 1)


class FCHarDNet(nn.Module):
    """FCHarDNet-70 semantic segmentation network.

    Parameters
    ----------
    num_classes : int
        Output classes (RUGD: 25, ids 0–24 with void).

    Notes
    -----
    ``forward(x)`` takes (N, 3, H, W) images normalised to about unit range and returns
    (N, num_classes, H, W) logits; `embed` returns the (N, 48, H/4, W/4) last hidden layer.
    """

    EMBEDDING_CHANNELS = 48

    def __init__(self, num_classes: int = 25):
        super().__init__()
        s = STEM_WIDTHS
        self.stem = nn.Sequential(
            ConvBnRelu(3, s[0], stride=2),
            ConvBnRelu(s[0], s[1]),
            ConvBnRelu(s[1], s[2], stride=2),
            ConvBnRelu(s[2], s[3]),
        )
        ch = s[3]
        self.blocks, self.transitions, skips = nn.ModuleList(), nn.ModuleList(), []
        for i, (growth, layers, width) in enumerate(
            zip(GROWTH_RATES, BLOCK_LAYERS, TRANSITION_WIDTHS, strict=True)
        ):
            block = HarDBlock(ch, growth, CHANNEL_MULTIPLIER, layers)
            self.blocks.append(block)
            if i < len(GROWTH_RATES) - 1:
                skips.append(block.out_channels)
            self.transitions.append(ConvBnRelu(block.out_channels, width, kernel=1))
            ch = width
        self.up_convs, self.up_blocks = nn.ModuleList(), nn.ModuleList()
        for i, skip in enumerate(reversed(skips)):
            cur = ch + skip
            self.up_convs.append(ConvBnRelu(cur, cur // 2, kernel=1))
            j = len(GROWTH_RATES) - 2 - i
            block = HarDBlock(cur // 2, GROWTH_RATES[j], CHANNEL_MULTIPLIER, BLOCK_LAYERS[j])
            self.up_blocks.append(block)
            ch = block.out_channels
        self.decoder_widths = [b.out_channels for b in self.up_blocks]
        self.classifier = nn.Conv2d(ch, num_classes, 1)

    def embed(self, x: torch.Tensor) -> torch.Tensor:
        """The 48-channel semantic embedding at 1/4 resolution."""
        x = self.stem(x)
        skips = []
        for i, (block, transition) in enumerate(zip(self.blocks, self.transitions, strict=True)):
            x = block(x)
            if i < len(self.blocks) - 1:
                skips.append(x)
            x = transition(x)
            if i < len(self.blocks) - 1:
                x = F.avg_pool2d(x, 2, 2, ceil_mode=True)
        for conv, block, skip in zip(self.up_convs, self.up_blocks, reversed(skips), strict=True):
            x = F.interpolate(x, size=skip.shape[2:], mode="bilinear", align_corners=True)
            x = block(conv(torch.cat([x, skip], 1)))
        return x

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        logits = self.classifier(self.embed(x))
        return F.interpolate(logits, size=x.shape[2:], mode="bilinear", align_corners=True)


PIXEL_MEAN, PIXEL_STD = 0.5, 0.25
"""Input normalisation: (rgb / 255 - mean) / std."""


def to_input(images: torch.Tensor) -> torch.Tensor:
    """uint8 images (N, H, W, 3) or (H, W, 3) → normalised float (N, 3, H, W)."""
    if images.dtype != torch.uint8 or images.shape[-1] != 3 or images.ndim not in (3, 4):
        raise ValueError(
            f"expected uint8 (N, H, W, 3) or (H, W, 3) images, got {images.dtype} {tuple(images.shape)}"
        )
    x = images[None] if images.ndim == 3 else images
    return (x.permute(0, 3, 1, 2).float() / 255.0 - PIXEL_MEAN) / PIXEL_STD
