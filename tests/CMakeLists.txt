# Cross-component tests are registered here by the components that need them.
