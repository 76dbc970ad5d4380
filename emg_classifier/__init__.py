"""EMG signal processing, features and the LDA classifier (pure Python core)."""
