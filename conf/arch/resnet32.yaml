# The released code's ResNet: 32 filters instead of 64.
name: resnet32
