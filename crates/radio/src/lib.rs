//! 3GPP indoor-factory path loss with exactly correlated shadowing: the SNR and spectral-efficiency maps of qosnav
