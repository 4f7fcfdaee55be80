"""Training: behaviour cloning of the speed policy and segmentation pre-training."""
