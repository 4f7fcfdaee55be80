"""Semantic segmentation data for pre-training the FCHarDNet-70 embedding.

``rugd`` reads RUGD-layout folders and ``offroad_sim`` generates a simulated off-road driving
dataset in the same layout. The network whose last hidden layer the speed policy uses is
trained (and exported) by `semloco.training.pretrain_segmentation`.
"""
