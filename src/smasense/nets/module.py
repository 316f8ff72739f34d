"""The LightningModule: MSE on displacement (seed eq. 6), Adam with the seed's hyper-parameters."""

from __future__ import annotations

import lightning as L
import torch

from smasense.nets.architectures import ArchSpec, SelfSensingNet


class SelfSensingModule(L.LightningModule):
    def __init__(self, arch: ArchSpec, lr: float = 1e-3, betas: tuple[float, float] = (0.9, 0.999),
                 output_bias_mm: float = 1.0):
        super().__init__()
        self.net = SelfSensingNet(arch, output_bias_mm)
        self.lr, self.betas = lr, tuple(betas)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)

    def _loss(self, batch):
        x, y = batch
        return torch.mean((self.net(x) - y) ** 2)

    def training_step(self, batch, batch_idx):
        loss = self._loss(batch)
        self.log("train_loss", loss, on_step=False, on_epoch=True, batch_size=len(batch[1]))
        return loss

    def validation_step(self, batch, batch_idx):
        loss = self._loss(batch)
        self.log("val_loss", loss, on_step=False, on_epoch=True, prog_bar=True, batch_size=len(batch[1]))

    def on_validation_epoch_end(self):
        loss = self.trainer.callback_metrics.get("val_loss")
        if loss is not None:
            self.log("val_rmse_epoch_mm", torch.sqrt(loss), prog_bar=True)  # on the validation subset

    def configure_optimizers(self):
        return torch.optim.Adam(self.parameters(), lr=self.lr, betas=self.betas)
