"""Semantic segmentation data and pre-training for the FCHarDNet-70 embedding.

``rugd`` reads RUGD-layout folders, ``offroad_sim`` generates a simulated off-road driving
dataset in the same layout, and ``pretrain`` trains (and exports) the segmentation network
whose last hidden layer the speed policy uses.
"""
