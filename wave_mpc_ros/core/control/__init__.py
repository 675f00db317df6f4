"""Control: the PD baselines, the paper's MPC, our fast MPC, the clairvoyant bound, the
fault supervisor and PD tuning.
"""
