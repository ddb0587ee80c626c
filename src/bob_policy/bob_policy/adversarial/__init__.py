"""Adversarial motion priors: a discriminator rewards moving like a dataset.

AMP (Peng et al. 2021) judges pairs of consecutive states, D(s, s'), against
pairs from motion clips; APP, the original work's idea, judges state-action pairs
D(s, a) against pairs recorded by running the trained specialists. Both share
the features of s (`features.py`), the network and the loss (`discriminator.py`):
least squares with a gradient penalty on the dataset's samples, and the style
reward max(0, 1 - 0.25 (D - 1)^2).
"""
