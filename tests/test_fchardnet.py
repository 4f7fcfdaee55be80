import torch

from semloco.perception import FCHarDNet
from semloco.perception.fchardnet import hard_links


def test_fchardnet70_has_4_1m_parameters_and_the_paper_decoder_widths():
    net = FCHarDNet(num_classes=25)
    params = sum(p.numel() for p in net.parameters())
    assert abs(params - 4.1e6) / 4.1e6 < 0.01, params
    assert net.decoder_widths == [214, 160, 78, 48]


def test_embedding_is_48_channels_at_quarter_resolution():
    net = FCHarDNet(num_classes=25).eval()
    with torch.no_grad():
        x = torch.zeros(1, 3, 96, 160)
        emb = net.embed(x)
        logits = net(x)
    assert emb.shape == (1, FCHarDNet.EMBEDDING_CHANNELS, 24, 40)
    assert logits.shape == (1, 25, 96, 160)


def test_harmonic_links_follow_powers_of_two():
    assert hard_links(1, 10, 1.7, 48)[0] == [0]
    assert hard_links(2, 10, 1.7, 48)[0] == [1, 0]
    assert hard_links(4, 10, 1.7, 48)[0] == [3, 2, 0]
    assert hard_links(6, 10, 1.7, 48)[0] == [5, 4]
    # a layer with more links is wider: growth × 1.7 per extra link, rounded to even
    assert hard_links(4, 10, 1.7, 48)[1] == 28
